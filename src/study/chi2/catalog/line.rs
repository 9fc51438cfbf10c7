//! The warps of the catalog on a line (linear, tent, exponential, tabulated 1D), in suite order.

use super::{Group, warp_case};
use crate::warp;

/// The line groups, in suite order.
pub(super) const GROUPS: &[Group] = &[
    ("linear_1d", || {
        vec![
            warp_case("linear_1d", warp::Linear1D::new(1.0, 3.0).expect("l")),
            warp_case("linear_1d", warp::Linear1D::new(2.0, 0.0).expect("l")),
        ]
    }),
    ("tent_1d", || {
        vec![warp_case("tent_1d", warp::Tent1D::new(0.7).expect("t"))]
    }),
    ("exponential_1d", || {
        vec![warp_case(
            "exponential_1d",
            warp::Exponential1D::new(3.0, 2.0).expect("e"),
        )]
    }),
    ("piecewise_constant_1d", || {
        vec![warp_case(
            "piecewise_constant_1d",
            warp::PiecewiseConstant1D::new(&[1.0, 0.0, 3.0, 0.5, 2.0, 0.0, 4.0]).expect("p"),
        )]
    }),
];
