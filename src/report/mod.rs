//! The report: the index page ([`index`]) and each experiment kind's writer (its `result.json`,
//! plots and tables). The writing itself (atomic files, JSON, PNG, plots, HTML pieces) is the
//! output layer, [`crate::output`]; the re-exports below keep the older `report::` paths working
//! while the kinds' writers move beside their kinds.

pub mod bench;
pub mod index;

pub use crate::output::OutputError as ReportError;
pub use crate::output::{
    Envelope, RunInfo, TEMP_MARKER, create_fresh, encode_png_rgb, ensure_dir, iso8601,
    remove_temp_files, write_atomic, write_bytes, write_json, write_png_indexed, write_png_rgb,
    write_text,
};

/// Plots and rasters, now [`crate::output::plot`] and [`crate::output::raster`].
pub mod plot {
    pub use crate::output::plot::*;
    pub use crate::output::raster::*;
}
