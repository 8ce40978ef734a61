//! wec-twin core: the physics of a heaving-buoy wave energy converter with a mechanical
//! power take-off. No rendering, no video, no command line here.
//!
//! Layers, each using only those above it:
//! - leaves: [`signals`] (the signal table), [`scenario`], [`waves`], [`hydro`], [`pto`],
//!   [`mechanism`], [`pose`];
//! - [`setup`] (a scenario prepared for a model), [`energy`] (ledger, window figures,
//!   audit), [`impacts`] (impacts and engagements priced one by one), [`model`] (the
//!   `Model` and `Hooks` contract);
//! - the models: [`lumped`], [`multibody`] (neither knows the other);
//! - [`run`] (the one driver), then its users [`validation`], [`sweep`] and [`regress`];
//! - [`sensors`] (a rig's sensors: seeded noise on the measured signals) sits beside the
//!   signal table;
//! - [`search`] (bounded search of one parameter) is a leaf any layer may use.

pub mod builtin;
pub mod changes;
pub mod control;
pub mod divergence;
pub mod energy;
pub mod follow;
pub mod fuzz_entry;
pub mod hydro;
pub mod impacts;
pub mod lumped;
pub mod mechanism;
pub mod model;
pub mod multibody;
pub mod pose;
pub mod pto;
pub mod regress;
pub mod run;
pub mod scenario;
pub mod search;
pub mod sensors;
pub mod setup;
pub mod signals;
pub mod sweep;
pub mod validation;
pub mod waves;

pub use model::{Hooks, Model, ModelKind};
