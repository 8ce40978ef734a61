//! The rigid-body modes of the buoy: the one vocabulary every hydro layer shares.

/// The rigid-body modes the twin uses, in the order of every matrix and vector here.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Dof {
    /// Translation along +x, the direction the waves travel.
    Surge = 0,
    /// Translation along +z, up.
    Heave = 1,
    /// Rotation about +y through the origin (on the axis, at the still-water level).
    Pitch = 2,
}

impl Dof {
    /// All modes, in storage order.
    pub const ALL: [Dof; 3] = [Dof::Surge, Dof::Heave, Dof::Pitch];

    /// WAMIT's mode number (1 surge, 3 heave, 5 pitch).
    pub fn wamit_index(self) -> usize {
        match self {
            Dof::Surge => 1,
            Dof::Heave => 3,
            Dof::Pitch => 5,
        }
    }

    /// The mode of a WAMIT mode number, if the twin keeps it.
    pub fn from_wamit(i: usize) -> Option<Dof> {
        match i {
            1 => Some(Dof::Surge),
            3 => Some(Dof::Heave),
            5 => Some(Dof::Pitch),
            _ => None,
        }
    }

    /// Whether the mode is a rotation.
    pub fn is_rotation(self) -> bool {
        self == Dof::Pitch
    }

    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            Dof::Surge => "surge",
            Dof::Heave => "heave",
            Dof::Pitch => "pitch",
        }
    }
}
