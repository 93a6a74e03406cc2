//! How the finger fit weighs its points: all alike (the paper's fit), or each by the noise an
//! instrument model gives it off the surface, estimated from the cloud and the fit itself.
//!
//! A white-light pair sees each phalanx from one side: the points near the silhouette, where
//! the surface turns away from the camera, carry most of the information across the view but
//! are the noisiest (range noise grows with the incidence, and its component off the surface
//! falls only as its cosine). An unweighted fit lets them count as much as the others; a
//! weighted one counts each by 1/σ². The σ of each point is the instrument's declared model
//! (its datasheet, what a user of the real instrument knows), evaluated where the point lies:
//! its depth from the viewpoint and its incidence on the fitted cylinder. Nothing of the
//! truth goes in: not the true normal, not the true surface, not which points are outliers.

use super::three_cylinders::{Axes, V3};

/// An instrument's noise as the fit may know it: its declared model and where its rays come
/// from, in the frame of its own clouds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointNoise {
    /// Where the rays start, mm, instrument frame (the white light: its first camera).
    pub viewpoint_mm: [f64; 3],
    /// 1σ along the ray at normal incidence and at `reference_depth_mm`, mm.
    pub range_noise_mm: f64,
    /// The along-ray noise grows as 1 + gain·tan²(incidence).
    pub incidence_gain: f64,
    /// Depth at which `range_noise_mm` holds; the noise grows with the depth's square (stereo
    /// triangulation), mm.
    pub reference_depth_mm: f64,
    /// The coordinates' quantisation step, mm (0: none).
    pub resolution_mm: f64,
}

/// How the finger fit weighs its points.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Weighting {
    /// Every point alike, as the paper fits.
    Equal,
    /// After a first fit with every point alike, each point by 1/σ² of `PointNoise` at its
    /// depth and incidence on that fit's cylinder, fitted again from there.
    Noise(PointNoise),
}

impl PointNoise {
    /// 1σ off the surface, mm, of a point at `p` on a surface of unit normal `normal`: the
    /// along-ray noise projected on the normal, and the quantisation's step²/12.
    pub fn sigma_mm(&self, p: V3, normal: V3) -> f64 {
        let ray = p - V3::from(self.viewpoint_mm);
        let depth = ray.norm().max(1e-9);
        // The largest tan² the model takes (84° incidence): beyond it the cosine below is an
        // estimate from a fit, not worth a hundredfold weight.
        const TAN2_MAX: f64 = 100.0;
        let cos = (normal.dot(&ray) / depth).abs().clamp(1e-6, 1.0);
        let tan2 = ((1.0 - cos * cos) / (cos * cos)).min(TAN2_MAX);
        let depth_scale = if self.reference_depth_mm > 0.0 {
            (depth / self.reference_depth_mm).powi(2)
        } else {
            1.0
        };
        let along = self.range_noise_mm * depth_scale * (1.0 + self.incidence_gain * tan2);
        let q2 = self.resolution_mm * self.resolution_mm / 12.0;
        ((along * cos).powi(2) + q2).sqrt()
    }
}

/// Each point's residual scale for the weighted fit of phalanx `j`, σ_ref/σ, with σ_ref the
/// phalanx's median σ (so a typical point keeps its residual, and the robust loss's scale,
/// set from the unweighted residuals, keeps its meaning). The normal is the fitted
/// cylinder's radial direction at the point.
pub(crate) fn residual_scales(
    points: &[V3],
    axes: &Axes,
    j: usize,
    noise: &PointNoise,
) -> Vec<f64> {
    let (h, d) = (axes.hinge[j], axes.dir[j]);
    let sigma: Vec<f64> = points
        .iter()
        .map(|p| {
            let w = p - h;
            let q = w - d * w.dot(&d);
            let n = q.norm();
            // On the axis the normal is undefined: weigh the point as seen square on.
            let normal = if n > 1e-12 {
                q / n
            } else {
                -(p - V3::from(noise.viewpoint_mm)).normalize()
            };
            noise.sigma_mm(*p, normal)
        })
        .collect();
    let mut sorted: Vec<f64> = sigma.iter().copied().filter(|s| s.is_finite()).collect();
    if sorted.is_empty() {
        return vec![1.0; points.len()];
    }
    let mid = sorted.len() / 2;
    let reference = *sorted.select_nth_unstable_by(mid, f64::total_cmp).1;
    sigma
        .iter()
        .map(|s| {
            if s.is_finite() && *s > 0.0 {
                reference / s
            } else {
                1.0
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn noise() -> PointNoise {
        PointNoise {
            viewpoint_mm: [0.0, 0.0, 0.0],
            range_noise_mm: 0.03,
            incidence_gain: 1.0,
            reference_depth_mm: 350.0,
            resolution_mm: 0.0,
        }
    }

    #[test]
    fn sigma_follows_the_declared_model() {
        let n = noise();
        // Square on at the reference depth: the range noise itself.
        let p = V3::new(0.0, 0.0, 350.0);
        assert!((n.sigma_mm(p, V3::new(0.0, 0.0, -1.0)) - 0.03).abs() < 1e-15);
        // Twice as deep: four times.
        let p2 = V3::new(0.0, 0.0, 700.0);
        assert!((n.sigma_mm(p2, V3::new(0.0, 0.0, 1.0)) - 0.12).abs() < 1e-15);
        // At 60° with gain 1: σ(1 + tan²)·cos = σ/cos = 2σ.
        let a = 60f64.to_radians();
        let normal = V3::new(a.sin(), 0.0, -a.cos());
        assert!((n.sigma_mm(p, normal) - 0.06).abs() < 1e-12);
        // Quantisation adds step²/12 in quadrature.
        let q = PointNoise {
            resolution_mm: 0.1,
            ..n
        };
        let expected = (0.03f64.powi(2) + 0.01 / 12.0).sqrt();
        assert!((q.sigma_mm(p, V3::new(0.0, 0.0, -1.0)) - expected).abs() < 1e-15);
    }

    #[test]
    fn the_limb_of_a_cylinder_seen_from_above_weighs_less() {
        // A cylinder along x at 350 mm below the viewpoint, radius 5: the point straight
        // under the viewpoint has the median's σ or less, the points at 80° round it more.
        let axes = Axes {
            hinge: [V3::new(-10.0, 0.0, 350.0); 3],
            dir: [V3::x(); 3],
        };
        let pts: Vec<V3> = (-8..=8)
            .map(|k| {
                let a = (k as f64 * 10.0).to_radians();
                V3::new(0.0, 5.0 * a.sin(), 350.0 - 5.0 * a.cos())
            })
            .collect();
        let s = residual_scales(&pts, &axes, 0, &noise());
        assert!(s[8] >= 1.0, "{s:?}");
        assert!(s[0] < 0.3 * s[8] && s[16] < 0.3 * s[8], "{s:?}");
        // Symmetric about the top.
        for k in 0..8 {
            assert!((s[k] - s[16 - k]).abs() < 1e-3 * s[k], "{s:?}");
        }
    }
}
