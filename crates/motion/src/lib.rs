//! Motions of a chosen design: minimum time along a path (TOPP-RA on
//! Theorem 2 / Corollary 2, MATH.md §8, `taut mintime`) and feedback
//! simulation with an uncertain plant (paper §6, MATH.md §9,
//! `taut simulate`). Their figures use `taut_plot`'s legend and font.

pub mod control;
pub mod trajectory;
