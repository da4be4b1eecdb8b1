//! Consolidation: sharp points move by their predicted displacement onto the crease; smooth
//! points stay where they are.

use crate::detect::Detection;

/// Every point of `points`, the sharp ones moved by their displacement (same units as both).
///
/// # Example
/// ```
/// use sfcnet::detect::Detection;
/// let d = Detection { sharp: vec![true, false], score: vec![1.0, 0.0],
///                     displacement: vec![[0.5, 0.0, 0.0], [9.0, 9.0, 9.0]] };
/// let c = sfcnet::detect::consolidate::consolidate(&[[0.0; 3], [1.0; 3]], &d);
/// assert_eq!(c, vec![[0.5, 0.0, 0.0], [1.0, 1.0, 1.0]]);
/// ```
pub fn consolidate(points: &[[f32; 3]], detection: &Detection) -> Vec<[f32; 3]> {
    points
        .iter()
        .zip(detection.sharp.iter().zip(&detection.displacement))
        .map(|(p, (&s, d))| if s { [p[0] + d[0], p[1] + d[1], p[2] + d[2]] } else { *p })
        .collect()
}

/// The consolidated positions of the sharp points only.
pub fn consolidated_sharp(points: &[[f32; 3]], detection: &Detection) -> Vec<[f32; 3]> {
    consolidate(points, detection).into_iter().zip(&detection.sharp).filter(|(_, s)| **s).map(|(p, _)| p).collect()
}
