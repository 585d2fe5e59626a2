//! Looking at one controller: the computations behind `servogp track`,
//! `sensitivity` and `explain` (the figures are drawn by
//! [`crate::figures`], the commands live in the binary).
//!
//! [`switched`] runs the PID and an evolved controller side by side and
//! lets the PID drive in given time intervals (the paper's Figure 12);
//! [`sensitivity`] scales one servo parameter at a time (Figure 11);
//! [`explain`] fits a controller's control signal by a PID-like linear law;
//! [`deployable`] checks whether a controller could go into a drive.

pub mod deployable;
pub mod explain;
pub mod sensitivity;
pub mod switched;
pub mod track;
