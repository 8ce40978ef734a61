//! The water (`[water]`): depth, density, gravity.

use std::fmt;

use serde::de::{self, Deserializer, Visitor};
use serde::{Deserialize, Serialize, Serializer};

use super::ctx::{positive, Ctx};
use super::raw::RawWater;
use super::Result;

/// The water (`[water]`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Water {
    /// Water depth (default 1.2 m, the tank).
    pub depth_m: Depth,
    /// Water density, kg/m³ (> 0, default 1000).
    pub density_kg_m3: f64,
    /// Gravitational acceleration, m/s² (> 0, default 9.81).
    pub gravity_m_s2: f64,
}

impl Default for Water {
    fn default() -> Self {
        Self {
            depth_m: Depth::Finite(1.2),
            density_kg_m3: 1000.0,
            gravity_m_s2: 9.81,
        }
    }
}

/// Water depth: a number of metres, or deep water (written `"inf"` in a file).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Depth {
    /// Finite depth, m (> 0).
    Finite(f64),
    /// Deep (infinite) water.
    Infinite,
}

impl Depth {
    /// The depth in metres; `f64::INFINITY` for deep water.
    pub fn metres(&self) -> f64 {
        match self {
            Depth::Finite(d) => *d,
            Depth::Infinite => f64::INFINITY,
        }
    }
}

impl Serialize for Depth {
    fn serialize<S: Serializer>(&self, serializer: S) -> std::result::Result<S::Ok, S::Error> {
        match self {
            Depth::Finite(d) => serializer.serialize_f64(*d),
            Depth::Infinite => serializer.serialize_str("inf"),
        }
    }
}

impl<'de> Deserialize<'de> for Depth {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> std::result::Result<Self, D::Error> {
        struct DepthVisitor;
        impl Visitor<'_> for DepthVisitor {
            type Value = Depth;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a depth in metres (a number > 0) or \"inf\" for deep water")
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> std::result::Result<Depth, E> {
                Ok(if v == f64::INFINITY {
                    Depth::Infinite
                } else {
                    Depth::Finite(v)
                })
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> std::result::Result<Depth, E> {
                Ok(Depth::Finite(v as f64))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> std::result::Result<Depth, E> {
                Ok(Depth::Finite(v as f64))
            }
            fn visit_str<E: de::Error>(self, v: &str) -> std::result::Result<Depth, E> {
                match v.trim().to_ascii_lowercase().as_str() {
                    "inf" | "+inf" | "infinite" | "infinity" | "deep" => Ok(Depth::Infinite),
                    _ => Err(E::invalid_value(de::Unexpected::Str(v), &self)),
                }
            }
        }
        deserializer.deserialize_any(DepthVisitor)
    }
}

pub(super) fn build_water(ctx: &Ctx, raw: RawWater) -> Result<Water> {
    let default = Water::default();
    let depth_m = match raw.depth_m.unwrap_or(default.depth_m) {
        Depth::Finite(d) => Depth::Finite(positive(
            ctx,
            "water.depth_m",
            d,
            "the water depth in m (or \"inf\" for deep water)",
        )?),
        Depth::Infinite => Depth::Infinite,
    };
    Ok(Water {
        depth_m,
        density_kg_m3: positive(
            ctx,
            "water.density_kg_m3",
            raw.density_kg_m3.unwrap_or(default.density_kg_m3),
            "the water density in kg/m³",
        )?,
        gravity_m_s2: positive(
            ctx,
            "water.gravity_m_s2",
            raw.gravity_m_s2.unwrap_or(default.gravity_m_s2),
            "the gravitational acceleration in m/s²",
        )?,
    })
}
