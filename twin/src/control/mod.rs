//! Control hardware of the device: the hydraulics of the variable-inertia flywheel and of the control stiffness mechanism.
pub mod hydraulics;
