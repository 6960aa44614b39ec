//! Physical constants the project uses, each defined once.

/// Standard gravity on Earth's surface as the project uses it, 9.81 m/s² (the
/// seed paper's gravity-levels table; the rig always works against it). The one
/// definition: the scenario, calibration and controllers all use this constant.
pub const EARTH_GRAVITY_MPS2: f64 = 9.81;
