//! The registered chi-square suite: every warp of [`crate::warp`] at two or three parameter
//! settings, and the planted bugs of [`crate::warp::planted`]. Each case erases its warp behind a
//! closure that runs the generic test, so the hot loop stays monomorphised per warp.
//!
//! This file holds the case type, the planted bugs and the selection (ids, globs); the correct
//! warps' parameter settings are tables by domain in `planar`, `spherical` and `line`.

mod line;
mod planar;
mod spherical;

use crate::check::test_warp_part;
use crate::stats::chi2::{Config, Counts, Done, IntegralCache, Outcome, Part};
use crate::stats::domain::{DomainError, DomainPoint};
use crate::warp::{Warp, planted};
use glam::{DVec2, DVec3};

type RunFn = Box<dyn Fn(&Config, &IntegralCache, Part) -> Result<Done, DomainError> + Send + Sync>;

/// One registered test.
pub struct Case {
    /// Warp id (the naming rule's id, without parameters), e.g. `uniform_cone`; planted bugs have
    /// ids starting with `planted_`.
    pub id: &'static str,
    /// Name with parameters, e.g. `uniform_cone(cos_max=0.5)`.
    pub name: String,
    /// Whether the claimed density is wrong on purpose.
    pub planted: bool,
    /// For planted bugs: what is wrong.
    pub defect: Option<&'static str>,
    /// For the subtle planted bugs: the fewest samples the gate tests it with
    /// ([`planted::gate_samples`]).
    pub gate_samples: Option<u64>,
    run: RunFn,
    cache: IntegralCache,
}

impl Case {
    /// Run the test with `cfg`: every case takes `cfg`'s cells and resolution (or its domain's
    /// default), as a user's warp does; no case has a grid of its own.
    pub fn run(&self, cfg: &Config) -> Result<Outcome, DomainError> {
        match self.part(cfg, Part::Whole)? {
            Done::Outcome(o) => Ok(*o),
            Done::Counts(_) => unreachable!("the whole test ends in an outcome"),
        }
    }

    /// The counts of the samples `range` of the test with `cfg` (a shard's part; see
    /// [`crate::stats::chi2::part`]).
    pub fn count(&self, cfg: &Config, range: std::ops::Range<u64>) -> Result<Counts, DomainError> {
        match self.part(cfg, Part::Count(range))? {
            Done::Counts(c) => Ok(c),
            Done::Outcome(_) => unreachable!("a count part ends in counts"),
        }
    }

    /// The test with `cfg` finished on the counts of all its samples: the outcome [`Case::run`]
    /// gives.
    pub fn finish(&self, cfg: &Config, counts: &Counts) -> Result<Outcome, DomainError> {
        match self.part(cfg, Part::Given(counts))? {
            Done::Outcome(o) => Ok(*o),
            Done::Counts(_) => unreachable!("a given part ends in an outcome"),
        }
    }

    fn part(&self, cfg: &Config, part: Part) -> Result<Done, DomainError> {
        (self.run)(cfg, &self.cache, part)
    }
}

fn warp_case<W>(id: &'static str, w: W) -> Case
where
    W: Warp + 'static,
    W::Point: DomainPoint,
{
    let name = w.name();
    Case {
        id,
        name,
        planted: false,
        defect: None,
        gate_samples: None,
        run: Box::new(move |cfg, cache, part| test_warp_part(&w, cfg, Some(cache), part)),
        cache: IntegralCache::default(),
    }
}

fn planted_case<W>(w: W, id: &'static str, defect: &'static str) -> Case
where
    W: Warp + 'static,
    W::Point: DomainPoint,
{
    Case {
        id,
        name: id.to_string(),
        planted: true,
        defect: Some(defect),
        gate_samples: planted::gate_samples(id),
        run: Box::new(move |cfg, cache, part| test_warp_part(&w, cfg, Some(cache), part)),
        cache: IntegralCache::default(),
    }
}

/// Builds the planted bugs' cases from their concrete types.
struct PlantedCases(Vec<Case>);

impl planted::Visitor for PlantedCases {
    fn line<W: Warp<Point = f64> + 'static>(
        &mut self,
        w: W,
        id: &'static str,
        defect: &'static str,
    ) {
        self.0.push(planted_case(w, id, defect));
    }
    fn planar<W: Warp<Point = DVec2> + 'static>(
        &mut self,
        w: W,
        id: &'static str,
        defect: &'static str,
    ) {
        self.0.push(planted_case(w, id, defect));
    }
    fn spherical<W: Warp<Point = DVec3> + 'static>(
        &mut self,
        w: W,
        id: &'static str,
        defect: &'static str,
    ) {
        self.0.push(planted_case(w, id, defect));
    }
}

/// A registered warp id and the builder of its cases (one per parameter setting). Cases are built
/// only when a selection may need them: building the whole registry (63 cases, environment-map
/// tables, spherical triangles) costs a fair part of a one-warp run.
type Group = (&'static str, fn() -> Vec<Case>);

/// The correct warps, grouped by id, in suite order: planar, then spherical, then line warps.
const CORRECT: [&[Group]; 3] = [planar::GROUPS, spherical::GROUPS, line::GROUPS];

/// Every correct warp of the library, at two or three parameter settings each.
pub fn correct_cases() -> Vec<Case> {
    correct_where(|_| true)
}

/// The correct cases whose id satisfies `wanted`, in suite order; the others are not built.
pub fn correct_where(wanted: impl Fn(&str) -> bool) -> Vec<Case> {
    CORRECT
        .iter()
        .copied()
        .flatten()
        .filter(|(id, _)| wanted(id))
        .flat_map(|(_, build)| build())
        .collect()
}

/// The planted bugs.
pub fn planted_cases() -> Vec<Case> {
    let mut v = PlantedCases(Vec::new());
    planted::visit_all(&mut v);
    v.0
}

/// The whole suite: correct cases first, then planted bugs.
pub fn suite() -> Vec<Case> {
    suite_where(|_| true)
}

/// The cases of [`suite`] whose id satisfies `wanted`, in suite order. Correct cases of other ids
/// are not built.
pub fn suite_where(wanted: impl Fn(&str) -> bool) -> Vec<Case> {
    let mut v = correct_where(&wanted);
    v.extend(planted_cases().into_iter().filter(|c| wanted(c.id)));
    v
}

/// Whether `pattern` may match some case of id `id` (see [`matches()`]): case names are the id or
/// the id followed by its parameters in parentheses, so a pattern without wildcards can only match
/// such a name if it starts with the id and a parenthesis.
pub fn may_match(pattern: &str, id: &str) -> bool {
    glob(pattern, id)
        || pattern.contains(['*', '?'])
        || pattern
            .strip_prefix(id)
            .is_some_and(|rest| rest.starts_with('('))
}

/// Whether `pattern` matches a case: equal to its id or name, or a glob (`*` any run, `?` one
/// character) over either.
pub fn matches(pattern: &str, case: &Case) -> bool {
    glob(pattern, case.id) || glob(pattern, &case.name)
}

/// Whether `text` matches `pattern` (`*` any run of characters, `?` one character).
pub fn glob(pattern: &str, text: &str) -> bool {
    let (p, t): (Vec<char>, Vec<char>) = (pattern.chars().collect(), text.chars().collect());
    // Iterative wildcard match with backtracking to the last star.
    let (mut i, mut j, mut star, mut mark) = (0usize, 0usize, None, 0usize);
    while j < t.len() {
        if i < p.len() && (p[i] == '?' || p[i] == t[j]) {
            i += 1;
            j += 1;
        } else if i < p.len() && p[i] == '*' {
            star = Some(i);
            mark = j;
            i += 1;
        } else if let Some(s) = star {
            i = s + 1;
            mark += 1;
            j = mark;
        } else {
            return false;
        }
    }
    while i < p.len() && p[i] == '*' {
        i += 1;
    }
    i == p.len()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stats::chi2::Cells;

    #[test]
    fn globs() {
        assert!(glob("cosine_*", "cosine_hemisphere"));
        assert!(glob("*cone*", "uniform_cone(cos_max=0.5)"));
        assert!(!glob("cone", "uniform_cone"));
        assert!(glob("g?x", "ggx"));
        assert!(glob("*", ""));
    }

    #[test]
    fn names_are_unique() {
        let s = suite();
        let mut names: Vec<&str> = s.iter().map(|c| c.name.as_str()).collect();
        names.sort();
        let n = names.len();
        names.dedup();
        assert_eq!(n, names.len(), "duplicate case names");
        assert!(s.iter().filter(|c| c.planted).count() >= 10);
    }

    /// Lazy selection relies on names being the id or the id with parameters in parentheses, and
    /// must pick exactly the cases a filter over the whole suite would.
    #[test]
    fn lazy_selection_equals_filtering_the_whole_suite() {
        let all = suite();
        for c in &all {
            assert!(
                c.name == c.id || c.name.starts_with(&format!("{}(", c.id)),
                "{} / {}",
                c.id,
                c.name
            );
        }
        for p in [
            "cosine_hemisphere",
            "uniform_cone(cos_max=0.5)",
            "ggx*",
            "*disk*",
            "g?x",
            "planted_*",
            "nothing",
        ] {
            let lazy: Vec<String> = suite_where(|id| may_match(p, id))
                .into_iter()
                .filter(|c| matches(p, c))
                .map(|c| c.name)
                .collect();
            let eager: Vec<String> = all
                .iter()
                .filter(|c| matches(p, c))
                .map(|c| c.name.clone())
                .collect();
            assert_eq!(lazy, eager, "{p}");
        }
        // An exact id builds that id's cases only.
        assert_eq!(
            suite_where(|id| may_match("cosine_hemisphere", id)).len(),
            1
        );
    }

    #[test]
    fn a_registered_lobe_gets_the_cells_a_user_warp_gets() {
        let case = correct_where(|id| id == "ggx")
            .into_iter()
            .find(|c| c.name == "ggx(alpha=0.3)")
            .expect("ggx(alpha=0.3)");
        let cfg = |cells| Config {
            samples: 20_000,
            cells,
            ..Config::default()
        };
        let own = case.run(&cfg(Cells::EqualArea)).unwrap();
        assert_eq!(own.resolution, [101, 50]);
        let rule = case
            .run(&Config {
                samples: 20_000,
                ..Config::default()
            })
            .unwrap();
        // The default's 101 azimuthal cells, and at most 50 z rows (quantiles may merge), none
        // of them below the horizon but the one zero row.
        assert_eq!(rule.resolution[0], 101, "{:?}", rule.resolution);
        assert!(
            (30..=51).contains(&rule.resolution[1]),
            "{:?}",
            rule.resolution
        );
        assert!(rule.accepted, "{}", rule.reason);
        // Two resolutions, Bonferroni over the two; equal areas have one.
        let c = rule.coarse.as_ref().expect("the coarse test");
        assert!(
            c.resolution[0] <= 8 && c.resolution[1] <= 8,
            "{:?}",
            c.resolution
        );
        assert!(c.dof > 0 && c.dof < rule.dof.unwrap());
        let p = (2.0 * c.fine_p_value.min(c.p_value)).min(1.0);
        assert_eq!(rule.p_value, Some(p));
        assert!(own.coarse.is_none());
    }

    /// Why the rule tests two resolutions: a GGX lobe 0.8 % too wide, at N = 10^6 and the gate's
    /// level, seed 0 (fixed before the run). Its power there is 290/300 on the rule
    /// (`experiments/rule/chi2-subtle-power-rule.toml`), so this test fails for about 3 % of
    /// seeds; the fine grid alone found it at 1 of 100 seeds.
    #[test]
    fn the_coarse_resolution_sees_a_lobe_width_error_the_fine_grid_misses() {
        use crate::study::chi2::{Spec, alpha_per_test};
        let alpha = alpha_per_test(&Spec::default()).unwrap();
        let case = planted_cases()
            .into_iter()
            .find(|c| c.id == "planted_ggx_alpha_0p8pct_no_inverse")
            .expect("the bug");
        let cfg = Config {
            samples: 1_000_000,
            alpha,
            keep_points: 0,
            ..Config::default()
        };
        let o = case.run(&cfg).unwrap();
        let c = o.coarse.as_ref().expect("the coarse test");
        assert!(!o.accepted, "{}", o.reason);
        assert!(
            o.reason.contains("coarse") && o.reason.contains("Bonferroni"),
            "{}",
            o.reason
        );
        assert!(c.p_value < alpha / 2.0, "coarse p = {}", c.p_value);
        assert!(c.fine_p_value >= alpha, "fine p = {}", c.fine_p_value);
    }
}
