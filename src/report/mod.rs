//! The report: the index page `reports/index.html` ([`index`]) over every experiment's directory.
//! Each experiment kind's writer lives beside its kind (`study::<kind>::report`); the writing
//! itself (atomic files, JSON, PNG, plots, HTML pieces) is the output layer, [`crate::output`].

pub mod index;
