//! Point sets: generation from a sampler (in parallel, deterministic), and CSV / JSON text formats.

use super::{Sampler, SamplerError, SamplerKind};
use glam::UVec2;
use rayon::prelude::*;
use serde::Serialize;

/// Points generated per parallel task. Fixed, so the work split never depends on the thread count
/// (it would not matter anyway: every value is a pure function of its coordinates).
pub const CHUNK_POINTS: usize = 8192;

/// Largest point set held in memory, in values (`n * dims`): 2^26 doubles = 512 MiB.
pub const MAX_VALUES: u64 = 1 << 26;

/// `n` points in `[0, 1)^dims`, row-major: coordinate `k` of point `i` is `data[i * dims + k]`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PointSet {
    /// Number of points.
    pub n: usize,
    /// Dimensions.
    pub dims: usize,
    /// Coordinates, row-major.
    pub data: Vec<f64>,
}

impl PointSet {
    /// Wrap row-major data (`data.len()` must be `n * dims`).
    pub fn new(dims: usize, data: Vec<f64>) -> PointSet {
        assert!(
            dims > 0 && data.len().is_multiple_of(dims),
            "point data is not n x dims"
        );
        PointSet {
            n: data.len() / dims,
            dims,
            data,
        }
    }

    /// Point `i`.
    #[inline]
    pub fn point(&self, i: usize) -> &[f64] {
        &self.data[i * self.dims..(i + 1) * self.dims]
    }

    /// Iterator over points.
    pub fn iter(&self) -> std::slice::ChunksExact<'_, f64> {
        self.data.chunks_exact(self.dims)
    }

    /// The 2D projection on dimensions `(a, b)`.
    pub fn project2(&self, a: usize, b: usize) -> PointSet {
        let data = self.iter().flat_map(|p| [p[a], p[b]]).collect();
        PointSet {
            n: self.n,
            dims: 2,
            data,
        }
    }

    /// The first `m` points.
    pub fn prefix(&self, m: usize) -> PointSet {
        let m = m.min(self.n);
        PointSet {
            n: m,
            dims: self.dims,
            data: self.data[..m * self.dims].to_vec(),
        }
    }

    /// CSV text: one point per line, coordinates separated by commas, shortest round-trip decimals.
    pub fn to_csv(&self) -> String {
        let mut out = Vec::with_capacity(self.data.len() * 20);
        self.write_csv(&mut out)
            .expect("writing to a Vec cannot fail");
        String::from_utf8(out).expect("CSV is ASCII")
    }

    /// Stream the CSV text of [`PointSet::to_csv`] to `w` (no whole-file buffer).
    pub fn write_csv<W: std::io::Write>(&self, mut w: W) -> std::io::Result<()> {
        for p in self.iter() {
            for (k, x) in p.iter().enumerate() {
                if k > 0 {
                    w.write_all(b",")?;
                }
                write!(w, "{x}")?;
            }
            w.write_all(b"\n")?;
        }
        w.flush()
    }
}

/// Errors reading a user's point file.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PointsError {
    /// A field is not a number.
    #[error("line {line}, column {column}: '{text}' is not a number")]
    NotANumber {
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// The field.
        text: String,
    },
    /// A value is outside `[0, 1)`.
    #[error("line {line}, column {column}: value {value} is outside [0, 1)")]
    OutOfRange {
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// The value.
        value: f64,
    },
    /// Lines have different numbers of coordinates.
    #[error("line {line} has {got} coordinates but the first point has {expected}")]
    Ragged {
        /// 1-based line.
        line: usize,
        /// Count on this line.
        got: usize,
        /// Count on the first data line.
        expected: usize,
    },
    /// No points.
    #[error("the file holds no points")]
    Empty,
    /// Too many values.
    #[error("the file holds more than {0} values")]
    TooLarge(u64),
}

/// Parse CSV point text: one point per line, fields separated by commas, semicolons, tabs or spaces;
/// blank lines and lines starting with `#` are skipped, and so is a first line that is not numeric
/// (a header). Every value must be in `[0, 1)`.
pub fn parse_csv(text: &str) -> Result<PointSet, PointsError> {
    let mut data = Vec::new();
    let mut dims = 0usize;
    let mut seen_data = false;
    for (ln, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let fields: Vec<&str> = line
            .split(|c: char| c == ',' || c == ';' || c.is_whitespace())
            .filter(|f| !f.is_empty())
            .collect();
        let parsed: Vec<Result<f64, usize>> = fields
            .iter()
            .enumerate()
            .map(|(c, f)| f.parse::<f64>().map_err(|_| c))
            .collect();
        if !seen_data && parsed.iter().all(|r| r.is_err()) {
            seen_data = true; // a header line
            continue;
        }
        seen_data = true;
        if dims == 0 {
            dims = fields.len();
        } else if fields.len() != dims {
            return Err(PointsError::Ragged {
                line: ln + 1,
                got: fields.len(),
                expected: dims,
            });
        }
        for (c, r) in parsed.into_iter().enumerate() {
            let v = r.map_err(|c| PointsError::NotANumber {
                line: ln + 1,
                column: c + 1,
                text: fields[c].into(),
            })?;
            if !(0.0..1.0).contains(&v) {
                return Err(PointsError::OutOfRange {
                    line: ln + 1,
                    column: c + 1,
                    value: v,
                });
            }
            data.push(v);
        }
        if data.len() as u64 > MAX_VALUES {
            return Err(PointsError::TooLarge(MAX_VALUES));
        }
    }
    if data.is_empty() {
        return Err(PointsError::Empty);
    }
    Ok(PointSet::new(dims, data))
}

/// `n` points of `kind` in `dims` dimensions: replicate `replicate` (= pixel `(replicate, 0)`) of
/// the sampler seeded with `seed`. Validates `n`, `dims` and memory; generated in parallel in chunks
/// of [`CHUNK_POINTS`], bit-identical for any thread count.
pub fn points(
    kind: &SamplerKind,
    n: u64,
    dims: u64,
    seed: u64,
    replicate: u32,
) -> Result<PointSet, SamplerError> {
    kind.validate_n(n)?;
    kind.validate_dims(dims)?;
    let values = n.saturating_mul(dims);
    if values > MAX_VALUES {
        return Err(SamplerError::TooLarge {
            values,
            limit: MAX_VALUES,
        });
    }
    let sampler = kind.build(n, seed)?;
    let (nu, d) = (n as usize, dims as usize);
    let mut data = vec![0.0; nu * d];
    let pixel = UVec2::new(replicate, 0);
    data.par_chunks_mut(CHUNK_POINTS * d)
        .enumerate()
        .for_each_init(
            || sampler.clone(),
            |s, (c, out)| s.fill(pixel, (c * CHUNK_POINTS) as u64, dims as u32, out),
        );
    Ok(PointSet {
        n: nu,
        dims: d,
        data,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_round_trip_and_errors() {
        let p = PointSet::new(2, vec![0.25, 0.5, 0.125, 0.999]);
        let q = parse_csv(&p.to_csv()).unwrap();
        assert_eq!(p, q);
        assert_eq!(parse_csv("x,y\n0.1,0.2\n").unwrap().n, 1);
        assert!(matches!(
            parse_csv("0.1,0.2\n0.3\n"),
            Err(PointsError::Ragged { line: 2, .. })
        ));
        assert!(matches!(
            parse_csv("0.1,1.0\n"),
            Err(PointsError::OutOfRange {
                line: 1,
                column: 2,
                ..
            })
        ));
        assert!(matches!(
            parse_csv("0.1,abc\n"),
            Err(PointsError::NotANumber {
                line: 1,
                column: 2,
                ..
            })
        ));
        assert!(matches!(parse_csv("# nothing\n"), Err(PointsError::Empty)));
    }
}
