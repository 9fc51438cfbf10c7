//! The expected counts' source: cell integrals of the claimed density, memoised per test name,
//! domain and resolution across the seeds of a study.

use crate::stats::domain::{CellIntegrals, DensityFault, Domain, DomainError, Grid};

/// Memo of cell integrals per (domain, resolution): the expected counts of a test do not depend on
/// the seed, so studies that repeat a test over many seeds integrate once.
#[derive(Debug, Default)]
pub struct IntegralCache {
    map: std::sync::Mutex<Vec<CacheEntry>>,
}

/// (test name, domain, resolution) and its integrals.
type CacheEntry = (String, Domain, [u32; 2], Integrals);

/// Shared cell integrals, or the density's fault.
pub type Integrals = std::sync::Arc<Result<CellIntegrals, DensityFault>>;

impl IntegralCache {
    /// Keyed by the test's name (which names the density and its parameters), domain and
    /// resolution.
    pub fn get_or_compute(
        &self,
        name: &str,
        grid: &Grid,
        f: impl FnOnce() -> Result<Result<CellIntegrals, DensityFault>, DomainError>,
    ) -> Result<Integrals, DomainError> {
        let res = [grid.nx, grid.ny];
        let hit = self
            .map
            .lock()
            .expect("cache lock")
            .iter()
            .find(|(n, d, r, _)| n == name && *d == grid.domain && *r == res)
            .map(|e| e.3.clone());
        if let Some(hit) = hit {
            return Ok(hit);
        }
        let v = std::sync::Arc::new(f()?);
        self.map
            .lock()
            .expect("cache lock")
            .push((name.to_string(), grid.domain, res, v.clone()));
        Ok(v)
    }
}
