//! The one place where kairos's nalgebra vectors meet parry's glam types.

use kairos_model::Vec2;
use parry2d_f64::math::Vector;

pub(crate) fn to_parry(v: Vec2) -> Vector {
    Vector::new(v.x, v.y)
}

pub(crate) fn from_parry(v: Vector) -> Vec2 {
    Vec2::new(v.x, v.y)
}
