//! Angles of a sweep estimated by someone else: an external reconstructor's poses or an
//! estimates file, read with the same definitions as the built-in pipeline's fits.
//!
//! When every pose that has an estimate gives its three axis directions, all three angles are
//! read from them exactly as from the built-in fits (about the sweep's finger plane, the
//! proximal one from the reference pose's proximal axis: [`sweep_angles_of`]). Otherwise each
//! pose's `joint_deg` is taken as given, its proximal angle less the reference pose's (one
//! call of a program cannot see the sweep's reference).

use super::angles::sweep_angles_of;

/// One pose's estimate: joint angles in degrees (proximal, medial, distal) and, optionally,
/// each phalanx's axis direction (base to tip, in the cloud's frame).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PoseEstimate {
    pub joint_deg: [f64; 3],
    pub axes: Option<[[f64; 3]; 3]>,
}

/// The poses' joint angles in the shared definition; a pose without an estimate keeps its
/// reason.
pub fn estimate_angles(poses: &[Result<PoseEstimate, String>]) -> Vec<Result<[f64; 3], String>> {
    let reference = poses.iter().position(Result::is_ok);
    let all_axes = poses
        .iter()
        .all(|r| r.as_ref().map_or(true, |p| p.axes.is_some()));
    let swept = if all_axes {
        let dirs: Vec<Option<[[f64; 3]; 3]>> = poses
            .iter()
            .map(|r| r.as_ref().ok().and_then(|p| p.axes))
            .collect();
        sweep_angles_of(&dirs)
    } else {
        None
    };
    poses
        .iter()
        .enumerate()
        .map(|(k, r)| {
            let p = r.as_ref().map_err(Clone::clone)?;
            match &swept {
                Some(a) => a.joint_deg[k].ok_or_else(|| "no angles".to_string()),
                None => {
                    let r0 = reference.and_then(|i| poses[i].as_ref().ok());
                    let p0 = r0.map_or(0.0, |r| r.joint_deg[0]);
                    Ok([p.joint_deg[0] - p0, p.joint_deg[1], p.joint_deg[2]])
                }
            }
        })
        .collect()
}
