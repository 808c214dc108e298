//! The one place where kairos's nalgebra vectors meet rapier's glam types.

use kairos_model::Vec2;
use rapier2d_f64::math::Vector;

pub(crate) fn to_rapier(v: Vec2) -> Vector {
    Vector::new(v.x, v.y)
}

pub(crate) fn from_rapier(v: Vector) -> Vec2 {
    Vec2::new(v.x, v.y)
}
