//! A pose's cloud into three phalanx clouds (paper §3.2): laser clouds arrive one per phalanx
//! and are purged; a white-light cloud is classified by nearest paint, cleaned up by a
//! majority vote, split by class and each phalanx class purged.
//!
//! The steps: `grid` (points binned into cubic cells, the neighbourhood queries of the
//! others), `purge` (radius outliers), `cluster` (detached clusters), `segment` (nearest
//! paint), `vote` (the majority vote).

mod cluster;
mod grid;
mod purge;
mod segment;
mod vote;

pub use cluster::main_clusters;
pub use purge::radius_inliers;
pub use segment::nearest_colour;
pub use vote::majority_vote;

use crate::reconstruct::error::ReconstructError;

/// What the split reads of the reconstruction settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SplitSettings {
    /// Radius-outlier purge: a point needs `purge_min_neighbours` others within this radius.
    pub purge_radius_mm: f64,
    pub purge_min_neighbours: usize,
    /// The majority vote's radius (see `vote.rs`); 0 turns the vote off.
    pub vote_radius_mm: f64,
    /// Detached-cluster purge: clusters of touching grid cells this wide (0 turns it off);
    /// clusters with fewer than `cluster_min_share` of the largest one's points go.
    pub cluster_gap_mm: f64,
    pub cluster_min_share: f64,
}

/// A pose's cloud split into the three phalanges (proximal, medial, distal), mm, instrument
/// frame, with what the purge and the clean-up removed or changed.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PhalanxClouds {
    pub clouds: [Vec<[f64; 3]>; 3],
    /// Points dropped as isolated outliers.
    pub purged: usize,
    /// Points dropped with a detached cluster (see `cluster.rs`).
    pub detached: usize,
    /// Points whose colour class the majority vote changed.
    pub relabelled: usize,
    /// Points of other classes (base, table, background) left out.
    pub other: usize,
}

fn check_finite(points: &[[f64; 3]]) -> Result<(), ReconstructError> {
    match points.iter().position(|p| !p.iter().all(|x| x.is_finite())) {
        Some(index) => Err(ReconstructError::NonFinite { index }),
        None => Ok(()),
    }
}

/// The points that survive the radius-outlier purge and the detached-cluster purge, and how
/// many each dropped.
fn purge(points: &[[f64; 3]], settings: &SplitSettings) -> (Vec<[f64; 3]>, usize, usize) {
    let keep = radius_inliers(
        points,
        settings.purge_radius_mm,
        settings.purge_min_neighbours,
    );
    let kept = select(points, &keep);
    let isolated = points.len() - kept.len();
    if settings.cluster_gap_mm == 0.0 {
        return (kept, isolated, 0);
    }
    let main = main_clusters(&kept, settings.cluster_gap_mm, settings.cluster_min_share);
    let clustered = select(&kept, &main);
    let detached = kept.len() - clustered.len();
    (clustered, isolated, detached)
}

/// Laser clouds arrive one per phalanx: each is purged of isolated points.
pub fn split_labelled(
    clouds: &[Vec<[f64; 3]>; 3],
    settings: &SplitSettings,
) -> Result<PhalanxClouds, ReconstructError> {
    let mut out = PhalanxClouds::default();
    for (j, c) in clouds.iter().enumerate() {
        check_finite(c).map_err(|e| e.in_phalanx(j))?;
        let (kept, dropped, detached) = purge(c, settings);
        out.clouds[j] = kept;
        out.purged += dropped;
        out.detached += detached;
    }
    Ok(out)
}

/// A white-light cloud is one merged cloud: each point goes to the nearest of `paints`
/// (proximal, medial, distal, then any other classes such as base and table), the majority
/// vote cleans the classes up, the phalanx classes are kept and purged of isolated points.
pub fn split_by_colour(
    points: &[[f64; 3]],
    colours: &[[u8; 3]],
    paints: &[[u8; 3]],
    settings: &SplitSettings,
) -> Result<PhalanxClouds, ReconstructError> {
    if paints.len() < 3 {
        return Err(ReconstructError::Input(format!(
            "expected at least 3 paints (proximal, medial, distal), found {}",
            paints.len()
        )));
    }
    if colours.len() != points.len() {
        return Err(ReconstructError::Input(format!(
            "{} points but {} colours",
            points.len(),
            colours.len()
        )));
    }
    check_finite(points)?;
    let first = nearest_colour(colours, paints);
    let classes = majority_vote(points, &first, paints.len(), settings.vote_radius_mm);
    let mut out = PhalanxClouds {
        relabelled: first.iter().zip(&classes).filter(|(a, b)| a != b).count(),
        ..PhalanxClouds::default()
    };
    let mut split: [Vec<[f64; 3]>; 3] = Default::default();
    for (p, &c) in points.iter().zip(&classes) {
        if c < 3 {
            split[c].push(*p);
        } else {
            out.other += 1;
        }
    }
    for (j, c) in split.into_iter().enumerate() {
        let (kept, dropped, detached) = purge(&c, settings);
        // Empty, or only isolated stray points (mixed colours along another body's edge).
        if kept.is_empty() {
            return Err(ReconstructError::EmptyClass {
                phalanx: crate::Phalanx::ALL[j],
            });
        }
        out.clouds[j] = kept;
        out.purged += dropped;
        out.detached += detached;
    }
    Ok(out)
}

/// The points whose flag is set.
pub(crate) fn select(points: &[[f64; 3]], keep: &[bool]) -> Vec<[f64; 3]> {
    points
        .iter()
        .zip(keep)
        .filter(|(_, k)| **k)
        .map(|(p, _)| *p)
        .collect()
}
