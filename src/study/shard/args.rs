//! Which shard a process runs: `m/n` from the command line, or the job array's own index (Slurm
//! array variables, a Kubernetes Indexed Job's completion index), checked.

use crate::study::SpecError;
use serde::{Deserialize, Serialize};
use std::ops::Range;

/// Shard `m` of `n` (`0 <= m < n`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// This shard's index.
    pub m: u32,
    /// How many shards.
    pub n: u32,
}

/// At most this many shards (a partial per shard; far more than any array a cluster takes).
pub const MAX_SHARDS: u32 = 1 << 20;

impl Shard {
    /// `m/n`, checked.
    pub fn new(m: u32, n: u32) -> Result<Shard, SpecError> {
        if n == 0 || n > MAX_SHARDS {
            return Err(SpecError::field(
                "shard",
                format!("{m}/{n}"),
                "m/n with 1 <= n <= 2^20",
            ));
        }
        if m >= n {
            return Err(SpecError::field(
                "shard",
                format!("{m}/{n}"),
                "m/n with 0 <= m < n",
            ));
        }
        Ok(Shard { m, n })
    }

    /// The units of this shard out of `total`: `[m total / n, (m + 1) total / n)`.
    pub fn range(self, total: u64) -> Range<u64> {
        let at = |k: u32| ((k as u128 * total as u128) / self.n as u128) as u64;
        at(self.m)..at(self.m + 1)
    }

    /// The partial file's name in its output directory.
    pub fn file_name(self) -> String {
        format!("partial-{:05}-of-{:05}.json", self.m, self.n)
    }

    /// The shard a job array gives this process, from `--shard auto` (or `auto/N`): Slurm's
    /// `SLURM_ARRAY_TASK_ID - SLURM_ARRAY_TASK_MIN` of `SLURM_ARRAY_TASK_COUNT` (step 1 only), or
    /// Kubernetes' `JOB_COMPLETION_INDEX` of `N` (an Indexed Job does not export its count).
    pub fn from_env(
        count: Option<u32>,
        var: &dyn Fn(&str) -> Option<String>,
    ) -> Result<Shard, SpecError> {
        let num = |name: &'static str| -> Result<Option<u64>, SpecError> {
            match var(name) {
                None => Ok(None),
                Some(v) => v
                    .trim()
                    .parse::<u64>()
                    .map(Some)
                    .map_err(|_| SpecError::field(name, v, "a non-negative integer")),
            }
        };
        let fits = |name: &'static str, v: u64| {
            u32::try_from(v).map_err(|_| SpecError::field(name, v, "below 2^32"))
        };
        if let Some(id) = num("SLURM_ARRAY_TASK_ID")? {
            let min = num("SLURM_ARRAY_TASK_MIN")?.unwrap_or(0);
            let Some(count) = num("SLURM_ARRAY_TASK_COUNT")? else {
                return Err(SpecError::Invalid(
                    "--shard auto: SLURM_ARRAY_TASK_ID is set but SLURM_ARRAY_TASK_COUNT is not"
                        .into(),
                ));
            };
            if let Some(step) = num("SLURM_ARRAY_TASK_STEP")?
                && step != 1
            {
                return Err(
                    SpecError::field("SLURM_ARRAY_TASK_STEP", step, "1").with_hint(
                        "submit the array as --array=0-(n-1) so that task ids are m = 0..n",
                    ),
                );
            }
            let m = id.checked_sub(min).ok_or_else(|| {
                SpecError::field("SLURM_ARRAY_TASK_ID", id, "at least SLURM_ARRAY_TASK_MIN")
            })?;
            let n = fits("SLURM_ARRAY_TASK_COUNT", count)?;
            return Shard::new(fits("SLURM_ARRAY_TASK_ID", m)?, n);
        }
        if let Some(idx) = num("JOB_COMPLETION_INDEX")? {
            let Some(n) = count else {
                return Err(SpecError::Invalid(
                    "--shard auto: JOB_COMPLETION_INDEX is set; give the job's completions as --shard auto/N".into(),
                ));
            };
            return Shard::new(fits("JOB_COMPLETION_INDEX", idx)?, n);
        }
        Err(SpecError::Invalid(
            "--shard auto: neither SLURM_ARRAY_TASK_ID (a Slurm job array) nor JOB_COMPLETION_INDEX (a Kubernetes Indexed Job) is set; give --shard m/n".into(),
        ))
    }
}

impl std::str::FromStr for Shard {
    type Err = String;
    /// `m/n`.
    fn from_str(s: &str) -> Result<Shard, String> {
        let (m, n) = s
            .split_once('/')
            .ok_or_else(|| format!("shard `{s}` must be m/n (0 <= m < n) or auto"))?;
        let m: u32 = m
            .trim()
            .parse()
            .map_err(|_| format!("shard `{s}`: m must be an integer"))?;
        let n: u32 = n
            .trim()
            .parse()
            .map_err(|_| format!("shard `{s}`: n must be an integer"))?;
        Shard::new(m, n).map_err(|e| e.to_string())
    }
}

/// What a command line asks for: a shard, or the job array's own index.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ShardArg {
    /// `--shard m/n`.
    Fixed(Shard),
    /// `--shard auto` or `--shard auto/N`.
    Auto(Option<u32>),
}

impl std::str::FromStr for ShardArg {
    type Err = String;
    fn from_str(s: &str) -> Result<ShardArg, String> {
        match s.strip_prefix("auto") {
            Some("") => Ok(ShardArg::Auto(None)),
            Some(rest) => {
                let n = rest
                    .strip_prefix('/')
                    .and_then(|n| n.parse::<u32>().ok())
                    .filter(|&n| (1..=MAX_SHARDS).contains(&n))
                    .ok_or_else(|| {
                        format!("shard `{s}` must be auto or auto/N with 1 <= N <= 2^20")
                    })?;
                Ok(ShardArg::Auto(Some(n)))
            }
            None => s.parse().map(ShardArg::Fixed),
        }
    }
}

impl ShardArg {
    /// The shard, reading the job array's variables for `auto`.
    pub fn resolve(self) -> Result<Shard, SpecError> {
        match self {
            ShardArg::Fixed(s) => Ok(s),
            ShardArg::Auto(count) => {
                let s = Shard::from_env(count, &|k| std::env::var(k).ok())?;
                match count {
                    Some(c) if c != s.n => Err(SpecError::Invalid(format!(
                        "--shard auto/{c}: the job array has {} tasks",
                        s.n
                    ))),
                    _ => Ok(s),
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shard_arguments_are_checked() {
        assert_eq!("2/7".parse::<Shard>().unwrap(), Shard { m: 2, n: 7 });
        for bad in ["7/7", "1/0", "x/2", "3", "-1/2"] {
            assert!(bad.parse::<Shard>().is_err(), "{bad}");
        }
        assert_eq!("auto".parse::<ShardArg>().unwrap(), ShardArg::Auto(None));
        assert_eq!(
            "auto/8".parse::<ShardArg>().unwrap(),
            ShardArg::Auto(Some(8))
        );
        assert!("auto/0".parse::<ShardArg>().is_err());
    }

    #[test]
    fn job_array_variables_give_the_shard() {
        let env = |pairs: &'static [(&'static str, &'static str)]| {
            move |k: &str| {
                pairs
                    .iter()
                    .find(|(a, _)| *a == k)
                    .map(|(_, v)| v.to_string())
            }
        };
        let slurm = env(&[
            ("SLURM_ARRAY_TASK_ID", "12"),
            ("SLURM_ARRAY_TASK_MIN", "10"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
            ("SLURM_ARRAY_TASK_STEP", "1"),
        ]);
        assert_eq!(Shard::from_env(None, &slurm).unwrap(), Shard { m: 2, n: 4 });
        let stepped = env(&[
            ("SLURM_ARRAY_TASK_ID", "2"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
            ("SLURM_ARRAY_TASK_STEP", "2"),
        ]);
        let e = Shard::from_env(None, &stepped).unwrap_err().to_string();
        assert!(e.contains("SLURM_ARRAY_TASK_STEP"), "{e}");
        let k8s = env(&[("JOB_COMPLETION_INDEX", "3")]);
        assert_eq!(
            Shard::from_env(Some(5), &k8s).unwrap(),
            Shard { m: 3, n: 5 }
        );
        let e = Shard::from_env(None, &k8s).unwrap_err().to_string();
        assert!(e.contains("auto/N"), "{e}");
        let e = Shard::from_env(None, &env(&[])).unwrap_err().to_string();
        assert!(e.contains("SLURM_ARRAY_TASK_ID"), "{e}");
    }
}
