//! Planted renderer bugs: deliberate mistakes, never active by default, that the agreement check
//! against Mitsuba 3 ([`super::agreement`]) must reject through the same code path users run.
