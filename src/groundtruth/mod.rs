//! Ground truth for training and evaluation: ABC-format models (a mesh and its sharp curves),
//! the synthetic CAD generator, the virtual scanner, area-uniform mesh sampling, and the point-to-feature oracle that labels
//! a sampled cloud against the true curves.

pub mod abc;
pub mod oracle;
pub mod sampling;
pub mod scan;
pub mod synth;
