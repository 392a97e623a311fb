use super::SurfaceResult;
pub struct Surface3d;
impl Surface3d { pub fn into_result(self, _p: f64) -> SurfaceResult { unimplemented!() } }
pub fn surface_3d(_c: &[[f64; 3]], _r: &[f64], _p: f64) -> Surface3d { Surface3d }
