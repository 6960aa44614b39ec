//! Spatial vectors and spatial inertia in world axes about a point O
//! (Featherstone, *Rigid Body Dynamics Algorithms*, 2008 (RBDA), ch. 2).

use nalgebra::{Matrix3, Vector3};

/// A spatial motion (ω; v_O) or force (n_O; f) vector, world axes, about O.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Spatial {
    pub(super) ang: Vector3<f64>,
    pub(super) lin: Vector3<f64>,
}

impl Spatial {
    pub(super) const ZERO: Spatial = Spatial {
        ang: Vector3::new(0.0, 0.0, 0.0),
        lin: Vector3::new(0.0, 0.0, 0.0),
    };
    pub(super) fn add(self, o: Spatial) -> Spatial {
        Spatial {
            ang: self.ang + o.ang,
            lin: self.lin + o.lin,
        }
    }
    pub(super) fn scale(self, s: f64) -> Spatial {
        Spatial {
            ang: self.ang * s,
            lin: self.lin * s,
        }
    }
    /// Motion cross motion, v ×ₘ m = (ω × m_ω; ω × m_v + v × m_ω) (RBDA eq. 2.31).
    pub(super) fn cross_motion(self, m: Spatial) -> Spatial {
        Spatial {
            ang: self.ang.cross(&m.ang),
            lin: self.ang.cross(&m.lin) + self.lin.cross(&m.ang),
        }
    }
    /// Motion cross force, v ×* f = (ω × n + v × f; ω × f) (RBDA eq. 2.32).
    pub(super) fn cross_force(self, f: Spatial) -> Spatial {
        Spatial {
            ang: self.ang.cross(&f.ang) + self.lin.cross(&f.lin),
            lin: self.ang.cross(&f.lin),
        }
    }
    /// The scalar product of a motion and a force vector (power).
    pub(super) fn dot(self, o: Spatial) -> f64 {
        self.ang.dot(&o.ang) + self.lin.dot(&o.lin)
    }
}

/// Spatial inertia about O in world axes: mass m, first moment h = m (c − O), and
/// rotational inertia about O, Ī = I_c + m([c]×[c]×ᵀ) (RBDA eq. 2.63).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct SpatialInertia {
    pub(super) mass_kg: f64,
    pub(super) h_kgm: Vector3<f64>,
    pub(super) i_kgm2: Matrix3<f64>,
}

impl SpatialInertia {
    pub(super) const ZERO: SpatialInertia = SpatialInertia {
        mass_kg: 0.0,
        h_kgm: Vector3::new(0.0, 0.0, 0.0),
        i_kgm2: Matrix3::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    };
    /// I·v = (Ī ω + h × v_O; m v_O − h × ω).
    pub(super) fn apply(&self, v: Spatial) -> Spatial {
        Spatial {
            ang: self.i_kgm2 * v.ang + self.h_kgm.cross(&v.lin),
            lin: v.lin * self.mass_kg - self.h_kgm.cross(&v.ang),
        }
    }
    pub(super) fn add(&mut self, o: &SpatialInertia) {
        self.mass_kg += o.mass_kg;
        self.h_kgm += o.h_kgm;
        self.i_kgm2 += o.i_kgm2;
    }
}
