//! The expected counts' source: cell integrals of the claimed density, memoised per test name and
//! grid (domain, resolution, cubature tolerance, number of samples) across the seeds of a study;
//! and the resolution rule's grids, memoised per test name, domain, resolution and tolerance.

use crate::stats::domain::{CellIntegrals, DensityFault, Domain, DomainError, Grid};

/// Memo of cell integrals per grid: the expected counts of a test do not depend on the seed, so
/// studies that repeat a test over many seeds integrate once. The whole grid is the key, as its
/// cubature tolerance and its number of samples (which sets how far cells are refined, see
/// [`Grid::with_samples`]) change the integrals: a study over several sample counts integrates
/// once per count.
#[derive(Debug, Default)]
pub struct IntegralCache {
    map: std::sync::Mutex<Vec<CacheEntry>>,
    grids: std::sync::Mutex<Vec<GridEntry>>,
}

/// (test name, domain, resolution, cubature tolerance) and the rule's grid.
type GridEntry = (String, Domain, [u32; 2], f64, Grid);

/// (test name, grid) and its integrals.
type CacheEntry = (String, Grid, Integrals);

/// Shared cell integrals, or the density's fault.
pub type Integrals = std::sync::Arc<Result<CellIntegrals, DensityFault>>;

impl IntegralCache {
    /// Keyed by the test's name (which names the density and its parameters) and the grid.
    pub fn get_or_compute(
        &self,
        name: &str,
        grid: &Grid,
        f: impl FnOnce() -> Result<Result<CellIntegrals, DensityFault>, DomainError>,
    ) -> Result<Integrals, DomainError> {
        let hit = self
            .map
            .lock()
            .expect("cache lock")
            .iter()
            .find(|(n, g, _)| n == name && g == grid)
            .map(|e| e.2.clone());
        if let Some(hit) = hit {
            return Ok(hit);
        }
        let v = std::sync::Arc::new(f()?);
        self.map
            .lock()
            .expect("cache lock")
            .push((name.to_string(), grid.clone(), v.clone()));
        Ok(v)
    }

    /// The resolution rule's grid of the test `name` on `domain` at `res` cells and cubature
    /// tolerance `rel` (it does not depend on the seed nor on the number of samples).
    pub fn grid_or_compute(
        &self,
        name: &str,
        domain: Domain,
        res: [u32; 2],
        rel: f64,
        f: impl FnOnce() -> Result<Grid, DomainError>,
    ) -> Result<Grid, DomainError> {
        let hit = self
            .grids
            .lock()
            .expect("cache lock")
            .iter()
            .find(|(n, d, r, t, _)| n == name && *d == domain && *r == res && *t == rel)
            .map(|e| e.4.clone());
        if let Some(hit) = hit {
            return Ok(hit);
        }
        let g = f()?;
        self.grids.lock().expect("cache lock").push((
            name.to_string(),
            domain,
            res,
            rel,
            g.clone(),
        ));
        Ok(g)
    }
}
