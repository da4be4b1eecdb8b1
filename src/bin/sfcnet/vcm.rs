//! `--method vcm`: CGAL's Voronoi covariance measure feature-edge test run through the
//! harness in `benches/cgal_vcm` (a separate program, so that CGAL stays out of the product).
//! The points go over in a temporary text file in the normalised frame; labels come back one
//! per line. There is no displacement: VCM only labels.

use std::path::PathBuf;
use std::process::Command;

use sfcnet::detect::{DetectError, Detection, Detector};

/// The harness and its parameters.
pub struct VcmDetector {
    /// The `sfcnet_vcm` executable.
    pub bin: PathBuf,
    /// Offset radius R.
    pub offset: f64,
    /// Convolution radius r.
    pub convolution: f64,
    /// Edge threshold of `vcm_is_on_feature_edge`.
    pub threshold: f64,
}

fn fail(reason: String) -> DetectError {
    DetectError::Parameter { name: "vcm", reason }
}

impl Detector for VcmDetector {
    fn name(&self) -> &str {
        "CGAL VCM"
    }

    fn detect(&self, points: &[[f32; 3]]) -> Result<Detection, DetectError> {
        let dir = tempfile::tempdir().map_err(|e| fail(e.to_string()))?;
        let (input, output) = (dir.path().join("in.xyz"), dir.path().join("labels.txt"));
        let text: String = points.iter().map(|p| format!("{} {} {}\n", p[0], p[1], p[2])).collect();
        std::fs::write(&input, text).map_err(|e| fail(e.to_string()))?;
        let out = Command::new(&self.bin)
            .arg(&input)
            .arg(&output)
            .args([self.offset, self.convolution, self.threshold].map(|v| v.to_string()))
            .output()
            .map_err(|e| fail(format!("{}: {e}", self.bin.display())))?;
        if !out.status.success() {
            return Err(fail(format!(
                "{} failed: {}",
                self.bin.display(),
                String::from_utf8_lossy(&out.stderr).trim()
            )));
        }
        let labels = std::fs::read_to_string(&output).map_err(|e| fail(e.to_string()))?;
        let sharp: Vec<bool> = labels.lines().map(|l| l.trim() == "1").collect();
        if sharp.len() != points.len() {
            return Err(fail(format!("{} labels for {} points", sharp.len(), points.len())));
        }
        let score = sharp.iter().map(|&s| s as u8 as f32).collect();
        Ok(Detection { sharp, score, displacement: vec![[0.0; 3]; points.len()] })
    }
}
