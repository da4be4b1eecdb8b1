//! Geometry the stages share: the point cloud and its attributes, triangle meshes, the
//! [-1,1]^3 frame, neighbourhoods, mesh sampling, curves, and analytic solids with exact creases.

pub mod cloud;
pub mod curves;
pub mod mesh;
pub mod neighbors;
pub mod normalize;
pub mod shapes;
