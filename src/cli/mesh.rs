//! `digitus mesh`: each link as the scanners see it, as binary STL in the link frame (mm), for
//! CloudCompare, MeshLab or Open3D: the as-built surface of `[phalanges.<name>.as_built]` (its
//! random form error drawn for the seed), the user's mesh as read, or the nominal cylinder
//! tessellated; each displaced off its pins by `[phalanges.<name>.pin] offset_mm` (a pin's
//! clearance is not in the mesh: it is where the load seats the link, pose by pose).

use std::path::Path;

use digitus::Phalanx;
use digitus::exchange::write_stl;
use digitus::instrument::Links;

use super::{Failure, write_atomic};

pub(crate) fn run(path: &Path, seed: Option<u64>, out: &Path) -> Result<(), Failure> {
    let _lock = super::output::lock_folder(out).map_err(Failure::Input)?;
    let s = digitus::scenario::load_file(path)?;
    let seed = seed.unwrap_or(s.seed);
    let meshes = Links::meshes(&s, seed);
    for p in Phalanx::ALL {
        let m = &meshes[p];
        let bytes = write_stl(m).map_err(|e| Failure::Other(e.into()))?;
        let file = out.join(format!("{p}.stl"));
        write_atomic(&file, &bytes).map_err(Failure::Other)?;
        outln!(
            "wrote {} ({} triangles; its closed shells enclose {:.1} mm³, overlaps counted in each)",
            file.display(),
            m.triangles.len(),
            m.volume()
        );
    }
    Ok(())
}
