//! `quadgait sweep SWEEP.toml`: many DART trials of one base scenario with
//! overrides, run in parallel as child processes of this binary.
//!
//! A sweep file:
//! ```toml
//! base = "../trot_phi0.toml"          # relative to the sweep file
//! set = ["trial.duration=10"]         # optional, applied to every trial first
//! [grid]                              # cartesian product, keys in file order,
//! "gait.heading_deg" = [0.0, 90.0]    # the first key varies slowest
//! "gait.step_length" = [0.05, 0.10]
//! ```
//! or, instead of `[grid]`, a list of cases, each `[[case]]` with `set = ["KEY=VALUE", ...]`.
//! Grid values are any TOML values (`"push.force" = [[0.0, 100.0, 0.0]]` sweeps a vector).
//!
//! # Push maps
//!
//! Instead of `[grid]` or `[[case]]`, a `[push_map]` table sweeps pushes on the base from every side
//! ([`PushMap`]):
//! ```toml
//! base = "../trot_phi0.toml"
//! set = ["trial.duration=12"]                  # may not set push.* itself
//! [push_map]
//! directions_deg = [0.0, 90.0, 180.0, 270.0]   # world frame, degrees from +x counter-clockwise
//! onsets = [6.3, 6.7]                          # push start times, s (absolute; say in a comment which
//!                                              # moments of the gait cycle they are)
//! impulses = [10.0, 20.0, 30.0]                # N s
//! duration = 0.1                               # s, default 0.1
//! target_ns = 20.0                             # optional: a dashed ring on push_map.png, N s
//! ```
//! It is a generated case list: the cartesian product, direction slowest, then onset, then impulse,
//! each case with the overrides `push.force=[F cos d, F sin d, 0.0]` (`F` = impulse / duration, N,
//! components rounded to 1e-6 N), `push.start=onset`, `push.duration=duration` after the sweep's `set`.
//! So `--list`, `--shard`, `--collect` and `exit.json` work as for any sweep. Its results.csv columns
//! are [`PUSH_MAP_KEYS`]: `push_map.direction_deg` and `push_map.impulse_ns` label the case (no trial is
//! given them), then the three overrides; results.png plots direction against impulse, the onsets
//! overlaid. The lists must be non-empty, finite and without repeats (directions also not modulo
//! 360 deg), impulses > 0, onsets >= 0, duration and target > 0, and every push must end within its
//! trial's `trial.duration`; errors name the sweep file and the key (`push_map.impulses`), exit 2.
//!
//! After a direct run (not a `--shard` run, which holds only its share) and after `--collect`, a push
//! map also writes next to results.csv ([`write_push_map`]):
//! - `push_map.csv`, one row per direction and onset in case order: `direction_deg`, `onset_s`,
//!   `max_impulse_survived_ns` (the largest impulse such that it and every smaller impulse of that
//!   direction and onset was survived; 0 when the smallest was not: [`max_impulse_survived`]),
//!   `all_onsets_ns` (the least of those over the direction's onsets, repeated on its rows),
//!   `first_failure_ns` and `first_failure` (the smallest impulse not survived: `fell` or
//!   `halted`), `missing` (the trials of the row without a summary, `NNN` space-separated).
//!   Survived ([`PushOutcome::of`]): `fell` false and exit status 0 (ran to its end without falling
//!   or halting); the verdict is results.csv's `passed` and not asked (a push may slide the feet
//!   and still be survived). A push that topples the robot is a fall, never survived. A trial without a summary (not collected, not run,
//!   or one that could not start) is missing, never a pass nor a fall: a maximum it leaves open (it lies
//!   below the first failure) is an empty cell, and so is `all_onsets_ns` of its direction.
//! - `push_map.png` ([`quadgait_viz::plot_push_map`]): polar, 0 deg to the right, radius in N s, one
//!   closed line per onset, the least over the onsets bold, rings at the impulses, the target dashed.
//!
//! Every trial's overrides are validated with [`Scenario::from_str_with`]
//! before any trial runs. Trial `i` runs as `quadgait trial BASE --set ...
//! --out DIR/trials/NNN` (separate processes, because in-process DART worlds
//! share a mutex); its `summary.json` gives the row of `DIR/results.csv`, and
//! `DIR/results.png` plots the sweep ([`quadgait_viz::plot_sweep`]) over its first two varying
//! numeric keys; the title names the other varying keys, whose trials share the plotted spots.
//!
//! Ctrl-C: no new trial starts, running trials are killed (their rows are
//! left out), finished rows are written; the command then exits 130.
//!
//! # Sweeps beyond one machine
//!
//! The sweep does not schedule across machines itself; it hands its trials to an
//! existing engine (GNU parallel, a Slurm job array, a plain shell loop) and
//! gathers what they wrote:
//!
//! - `--shard K/N` ([`Shard`]) runs (or lists) only the trials whose index `i`
//!   has `i % N == K - 1`, so N invocations with K = 1..=N cover the sweep
//!   exactly once (round-robin: every shard gets a share of each part of the grid).
//!   Trial folders keep the whole sweep's names (`trials/NNN`), so shards never collide.
//! - `--list` prints each trial (or the shard's) as one self-contained shell
//!   command line ([`trial_command_line`]): absolute binary, `trial`, absolute base
//!   scenario, every `--set`, `--out DIR/trials/NNN`. It is the very argument list
//!   a direct run passes ([`trial_args`]), so a line copied to another machine
//!   with the same paths runs the same trial.
//! - `--collect DIR...` ([`collect`]) rebuilds `results.csv` and `results.png` (and a push map's
//!   `push_map.csv` and `push_map.png`) from the trial folders under the given folders, as a direct
//!   run of the whole sweep would have written them.
//!
//! A direct (or sharded) run writes [`EXIT_FILE`] (`exit.json`: the trial
//! process's exit code, signal and wall time) into each trial's folder next to
//! the trial's own `summary.json`; with it, a collected row is byte-identical to
//! the direct run's row. A trial run from a `--list` line has no `exit.json`: its
//! exit status is derived from its summary as the `trial` command derives it
//! (fell or halted: 1, else 0) and its `wall_s` is the summary's `wall_s` (the
//! trial's loop only, without process start-up and writing the outputs, so a
//! little less than a direct run's process wall time); every other column agrees.

use std::ffi::{OsStr, OsString};
use std::fmt;
use std::fs::File;
use std::io::Write;
use std::os::unix::ffi::OsStrExt;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode, Stdio};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{mpsc, Arc};
use std::time::{Duration, Instant};

use quadgait_scenario::{Scenario, ScenarioError};
use serde::de::{Deserializer, MapAccess, SeqAccess, Visitor};
use serde::Deserialize;

use crate::error::AppError;

/// Largest number of trials one sweep file may expand to.
pub const MAX_TRIALS: usize = 100_000;

/// Exit code of a sweep stopped by Ctrl-C (128 + SIGINT).
pub const EXIT_INTERRUPTED: u8 = 130;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSweep {
    base: PathBuf,
    #[serde(default)]
    set: Vec<String>,
    grid: Option<GridTable>,
    #[serde(default)]
    case: Vec<RawCase>,
    push_map: Option<RawPushMap>,
}

/// `[push_map]` as written (checked by [`PushMap::from_raw`]).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPushMap {
    directions_deg: Vec<f64>,
    onsets: Vec<f64>,
    impulses: Vec<f64>,
    #[serde(default = "default_push_map_duration")]
    duration: f64,
    target_ns: Option<f64>,
}

fn default_push_map_duration() -> f64 {
    PUSH_MAP_DURATION
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCase {
    #[serde(default)]
    set: Vec<String>,
}

/// A `[grid]` entry: a list of values, or a sub-table (`[grid.gait]`, unquoted dotted keys).
#[derive(Debug)]
enum GridEntry {
    List(Vec<toml::Value>),
    Table(GridTable),
}

/// A table in document order (toml's own tables are sorted by key).
#[derive(Debug, Default)]
struct GridTable(Vec<(String, GridEntry)>);

struct GridVisitor;

impl<'de> Visitor<'de> for GridVisitor {
    type Value = GridEntry;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("an array of values for a scenario key")
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<GridEntry, A::Error> {
        let mut v = Vec::new();
        while let Some(x) = seq.next_element::<toml::Value>()? {
            v.push(x);
        }
        Ok(GridEntry::List(v))
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<GridEntry, A::Error> {
        let mut v = Vec::new();
        while let Some((k, e)) = map.next_entry::<String, GridEntry>()? {
            v.push((k, e));
        }
        Ok(GridEntry::Table(GridTable(v)))
    }
}

impl<'de> Deserialize<'de> for GridEntry {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(GridVisitor)
    }
}

impl<'de> Deserialize<'de> for GridTable {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        match d.deserialize_map(GridVisitor)? {
            GridEntry::Table(t) => Ok(t),
            GridEntry::List(_) => Err(serde::de::Error::custom("[grid] must be a table")),
        }
    }
}

fn flatten(prefix: &str, t: GridTable, out: &mut Vec<(String, Vec<toml::Value>)>) {
    for (k, e) in t.0 {
        let key = if prefix.is_empty() { k } else { format!("{prefix}.{k}") };
        match e {
            GridEntry::List(v) => out.push((key, v)),
            GridEntry::Table(sub) => flatten(&key, sub, out),
        }
    }
}

/// One trial of a sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct TrialSpec {
    /// 0-based; the trial's folder is `trials/NNN` with this number.
    pub index: usize,
    /// Every `KEY=VALUE` passed to the trial: the sweep's `set`, then its own.
    pub set: Vec<String>,
    /// This trial's value of each [`Sweep::keys`] entry (`None`: a case that leaves the key alone).
    pub values: Vec<Option<toml::Value>>,
}

/// A parsed sweep file.
#[derive(Debug, Clone, PartialEq)]
pub struct Sweep {
    /// The sweep file.
    pub source: PathBuf,
    /// The file's stem (default output folder `out/sweep_<name>`).
    pub name: String,
    /// The base scenario, resolved against the sweep file's folder.
    pub base: PathBuf,
    /// The swept keys: `[grid]` keys in file order, or every key a case sets, in order of first use.
    pub keys: Vec<String>,
    /// The trials, in run (and row) order.
    pub trials: Vec<TrialSpec>,
    /// The `[push_map]` table the trials were generated from (`None`: a `[grid]` or `[[case]]` sweep).
    pub push_map: Option<PushMap>,
}

fn invalid(file: &Path, key: &str, reason: impl Into<String>) -> AppError {
    AppError::Scenario {
        source: ScenarioError::Invalid { file: file.to_path_buf(), key: key.into(), reason: reason.into() },
    }
}

fn line_of(text: &str, offset: usize) -> usize {
    text.get(..offset).map(|s| s.matches('\n').count() + 1).unwrap_or(1)
}

/// `KEY=VALUE` → (KEY, VALUE as a TOML value, or as a string when it is not one).
fn split_assignment(s: &str) -> Option<(String, toml::Value)> {
    let (k, raw) = s.split_once('=')?;
    let key = k.trim();
    if key.is_empty() {
        return None;
    }
    let raw = raw.trim();
    let value = toml::from_str::<toml::Table>(&format!("v = {raw}"))
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| toml::Value::String(raw.to_string()));
    Some((key.to_string(), value))
}

/// A TOML value as `--set` text (inline TOML: `0.1`, `"trot"`, `[0.0, 100.0, 0.0]`).
pub fn value_text(v: &toml::Value) -> String {
    v.to_string()
}

impl Sweep {
    /// Read and parse a sweep file (no trial is validated: see [`Sweep::validate`]).
    pub fn parse_file(path: &Path) -> Result<Sweep, AppError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| ScenarioError::Io { file: path.to_path_buf(), reason: e.to_string() })?;
        Self::parse_str(&text, path)
    }

    /// Parse sweep text; `path` names it in messages and anchors `base`.
    pub fn parse_str(text: &str, path: &Path) -> Result<Sweep, AppError> {
        let raw: RawSweep = toml::from_str(text).map_err(|e| ScenarioError::Parse {
            file: path.to_path_buf(),
            line: e.span().map(|s| line_of(text, s.start)).unwrap_or(1),
            reason: e.message().trim().replace('\n', " "),
        })?;
        let name = path.file_stem().map(|s| s.to_string_lossy().to_string()).unwrap_or_else(|| "sweep".into());
        let base = path.parent().map(Path::to_path_buf).unwrap_or_default().join(&raw.base);
        for s in &raw.set {
            if split_assignment(s).is_none() {
                return Err(invalid(path, "set", format!("`{s}` is not KEY=VALUE")));
            }
        }
        if let Some(pm) = raw.push_map {
            if raw.grid.is_some() || !raw.case.is_empty() {
                return Err(invalid(path, "push_map", "use either [push_map] or [grid]/[[case]], not both"));
            }
            let pm = PushMap::from_raw(path, pm)?;
            let (keys, trials) = Self::expand_push_map(path, &pm, &raw.set)?;
            return Ok(Sweep { source: path.to_path_buf(), name, base, keys, trials, push_map: Some(pm) });
        }
        let (keys, trials) = match (raw.grid, raw.case.is_empty()) {
            (Some(_), false) => return Err(invalid(path, "case", "use either [grid] or [[case]], not both")),
            (None, true) => {
                return Err(invalid(
                    path,
                    "grid",
                    "a sweep needs a [grid] table, [[case]] entries or a [push_map] table",
                ))
            }
            (Some(grid), true) => Self::expand_grid(path, grid, &raw.set)?,
            (None, false) => Self::expand_cases(path, &raw.case, &raw.set)?,
        };
        Ok(Sweep { source: path.to_path_buf(), name, base, keys, trials, push_map: None })
    }

    /// The cases of a `[push_map]`: direction slowest, then onset, then impulse, each with
    /// `push.force`, `push.start` and `push.duration` after the sweep's `set` (which may not set
    /// `push.*` itself). The keys are [`PUSH_MAP_KEYS`].
    fn expand_push_map(
        path: &Path,
        pm: &PushMap,
        common: &[String],
    ) -> Result<(Vec<String>, Vec<TrialSpec>), AppError> {
        if let Some(s) = common.iter().find(|s| split_assignment(s).is_some_and(|(k, _)| k.starts_with("push."))) {
            return Err(invalid(
                path,
                "set",
                format!("`{s}`: [push_map] sets push.force, push.start and push.duration itself"),
            ));
        }
        let float = toml::Value::Float;
        let mut trials = Vec::with_capacity(pm.trials());
        for &d in &pm.directions_deg {
            for &onset in &pm.onsets {
                for &impulse in &pm.impulses {
                    let force = toml::Value::Array(pm.force(d, impulse).into_iter().map(float).collect());
                    let (start, duration) = (float(onset), float(pm.duration));
                    let mut set = common.to_vec();
                    set.push(format!("push.force={}", value_text(&force)));
                    set.push(format!("push.start={}", value_text(&start)));
                    set.push(format!("push.duration={}", value_text(&duration)));
                    let values = vec![Some(float(d)), Some(float(impulse)), Some(start), Some(force), Some(duration)];
                    trials.push(TrialSpec { index: trials.len(), set, values });
                }
            }
        }
        Ok((PUSH_MAP_KEYS.iter().map(|k| k.to_string()).collect(), trials))
    }

    fn expand_grid(path: &Path, grid: GridTable, common: &[String]) -> Result<(Vec<String>, Vec<TrialSpec>), AppError> {
        let mut axes = Vec::new();
        flatten("", grid, &mut axes);
        if axes.is_empty() {
            return Err(invalid(path, "grid", "no keys to sweep"));
        }
        let mut total: usize = 1;
        for (key, values) in &axes {
            let k = format!("grid.\"{key}\"");
            if values.is_empty() {
                return Err(invalid(path, &k, "empty list of values"));
            }
            total = match total.checked_mul(values.len()) {
                Some(t) if t <= MAX_TRIALS => t,
                _ => return Err(invalid(path, &k, format!("the grid has more than {MAX_TRIALS} trials"))),
            };
        }
        let keys: Vec<String> = axes.iter().map(|(k, _)| k.clone()).collect();
        let mut trials = Vec::with_capacity(total);
        for index in 0..total {
            // Mixed radix, the last key fastest: digit of axis a = (index / prod(len of later axes)) % len(a).
            let mut rest = index;
            let mut picks = vec![0usize; axes.len()];
            for (a, (_, values)) in axes.iter().enumerate().rev() {
                picks[a] = rest % values.len();
                rest /= values.len();
            }
            let mut set = common.to_vec();
            let mut vals = Vec::with_capacity(axes.len());
            for ((key, values), &p) in axes.iter().zip(&picks) {
                set.push(format!("{key}={}", value_text(&values[p])));
                vals.push(Some(values[p].clone()));
            }
            trials.push(TrialSpec { index, set, values: vals });
        }
        Ok((keys, trials))
    }

    fn expand_cases(
        path: &Path,
        cases: &[RawCase],
        common: &[String],
    ) -> Result<(Vec<String>, Vec<TrialSpec>), AppError> {
        if cases.len() > MAX_TRIALS {
            return Err(invalid(path, "case", format!("more than {MAX_TRIALS} cases")));
        }
        let mut keys: Vec<String> = Vec::new();
        let mut parsed = Vec::with_capacity(cases.len());
        for (i, c) in cases.iter().enumerate() {
            let mut pairs = Vec::with_capacity(c.set.len());
            for s in &c.set {
                let (k, v) = split_assignment(s)
                    .ok_or_else(|| invalid(path, &format!("case[{i}].set"), format!("`{s}` is not KEY=VALUE")))?;
                if !keys.contains(&k) {
                    keys.push(k.clone());
                }
                pairs.push((k, v));
            }
            parsed.push(pairs);
        }
        let trials = parsed
            .into_iter()
            .zip(cases)
            .enumerate()
            .map(|(index, (pairs, c))| {
                // The last assignment of a key wins, as it does in the scenario loader.
                let values =
                    keys.iter().map(|k| pairs.iter().rev().find(|(pk, _)| pk == k).map(|p| p.1.clone())).collect();
                let mut set = common.to_vec();
                set.extend(c.set.iter().cloned());
                TrialSpec { index, set, values }
            })
            .collect();
        Ok((keys, trials))
    }

    /// Check every trial's overrides against the base scenario (read once).
    /// The first failure names the sweep file, the key and the trial.
    pub fn validate(&self) -> Result<(), AppError> {
        let text = std::fs::read_to_string(&self.base)
            .map_err(|e| invalid(&self.source, "base", format!("{}: cannot read: {e}", self.base.display())))?;
        for t in &self.trials {
            let scenario = Scenario::from_str_with(&text, &self.base, &t.set);
            if let (Ok(sc), Some(_)) = (&scenario, &self.push_map) {
                // A push that would end after the trial is never applied whole: its trial would pass for nothing.
                if sc.push.start + sc.push.duration > sc.trial.duration + 1e-9 {
                    return Err(invalid(
                        &self.source,
                        "push_map.onsets",
                        format!(
                            "trial {}: the push at {} s for {} s ends after trial.duration = {} s",
                            trial_dir_name(t.index, self.trials.len()),
                            sc.push.start,
                            sc.push.duration,
                            sc.trial.duration
                        ),
                    ));
                }
            }
            if let Err(e) = scenario {
                let key = match &e {
                    ScenarioError::Override { assignment, .. } => {
                        assignment.split_once('=').map(|(k, _)| k.trim().to_string()).unwrap_or(assignment.clone())
                    }
                    ScenarioError::Invalid { key, .. } => key.clone(),
                    ScenarioError::Parse { .. } | ScenarioError::Io { .. } => "base".to_string(),
                };
                return Err(invalid(
                    &self.source,
                    &key,
                    format!("trial {}: {e}", trial_dir_name(t.index, self.trials.len())),
                ));
            }
        }
        Ok(())
    }

    /// [`Sweep::parse_file`] then [`Sweep::validate`].
    pub fn load(path: &Path) -> Result<Sweep, AppError> {
        let s = Self::parse_file(path)?;
        s.validate()?;
        Ok(s)
    }
}

/// `NNN`: the trial number zero-padded to at least 3 digits (more when there are more trials).
pub fn trial_dir_name(index: usize, total: usize) -> String {
    let width = total.saturating_sub(1).to_string().len().max(3);
    format!("{index:0width$}")
}

/// `--shard K/N`: the K-th of N disjoint parts of a sweep (1-based), the trials
/// with `index % N == K - 1`. Round-robin rather than contiguous blocks, so each
/// shard gets trials from every part of the grid and the shards take about as long.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// 1..=n.
    pub k: usize,
    /// ≥ 1.
    pub n: usize,
}

impl Shard {
    /// Parse `K/N` (decimal digits only, `1 <= K <= N`); the error names `--shard` and the reason.
    pub fn parse(text: &str) -> Result<Shard, AppError> {
        let bad = |reason: String| AppError::Input { key: "--shard".into(), reason: format!("`{text}`: {reason}") };
        let digits = |s: &str| -> Option<usize> {
            if s.is_empty() || !s.bytes().all(|b| b.is_ascii_digit()) {
                return None;
            }
            s.parse().ok()
        };
        let (k, n) = match text.split_once('/').map(|(k, n)| (digits(k), digits(n))) {
            Some((Some(k), Some(n))) => (k, n),
            _ => return Err(bad("not K/N with whole numbers K and N, e.g. 2/4".into())),
        };
        if n == 0 {
            return Err(bad("N must be at least 1".into()));
        }
        if k == 0 || k > n {
            return Err(bad(format!("K must be from 1 to N ({n})")));
        }
        Ok(Shard { k, n })
    }

    /// Whether trial `index` (0-based) belongs to this shard.
    pub fn selects(&self, index: usize) -> bool {
        index % self.n == self.k - 1
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(f, "{}/{}", self.k, self.n)
    }
}

impl Sweep {
    /// The trials a run with `shard` covers, in index order (every trial without one).
    pub fn selected(&self, shard: Option<Shard>) -> Vec<&TrialSpec> {
        self.trials.iter().filter(|t| shard.is_none_or(|s| s.selects(t.index))).collect()
    }
}

/// The scenario key a sweep adds to every trial when trials share the cores.
pub const SHARE_CORES_SET: &str = "runtime.spin_wait=false";

/// The scenario key a sweep puts before every trial's own keys: its planner runs on the loop's
/// thread. A sweep spreads its trials over the cores instead, and the planner thread's hand-over
/// every tick costs CPU a cluster bills (docs/measurements.md, Sweeps: throughput); the figures
/// are the same to the QP solver's tolerance, and the same whatever `--jobs` is.
pub const SWEEP_TRIAL_SET: &str = "runtime.solve_ahead=false";

/// The arguments (after the binary) of trial `t`'s process, writing into `dir`:
/// `trial BASE --no-snapshots --set runtime.solve_ahead=false --set KEY=VALUE... --out DIR`,
/// then `--set runtime.spin_wait=false` when `share_cores` (several trials at once: their
/// threads block instead of polling; a thread-layout key that changes wall times, not
/// figures). A trial of a sweep writes replay.html but no snapshot strip; a sweep's own `set`
/// may still turn `runtime.solve_ahead` back on.
/// The direct run spawns exactly these, and `--list` prints exactly these.
pub fn trial_args(base: &Path, t: &TrialSpec, dir: &Path, share_cores: bool) -> Vec<OsString> {
    let mut args: Vec<OsString> =
        vec!["trial".into(), base.into(), "--no-snapshots".into(), "--set".into(), SWEEP_TRIAL_SET.into()];
    for s in &t.set {
        args.push("--set".into());
        args.push(s.into());
    }
    args.push("--out".into());
    args.push(dir.into());
    if share_cores {
        args.push("--set".into());
        args.push(SHARE_CORES_SET.into());
    }
    args
}

/// One shell word: left bare when made only of characters no POSIX shell treats
/// specially (`A-Z a-z 0-9 _ - . / : , + = @ %`), else in single quotes, each `'`
/// written as `'\''` (close, escaped quote, reopen). Values such as
/// `push.force=[0.0, 900.0, 0.0]` hold brackets (globs) and spaces, so they are quoted.
pub fn shell_quote(arg: &OsStr) -> Vec<u8> {
    let b = arg.as_bytes();
    let plain = |c: &u8| c.is_ascii_alphanumeric() || b"_-./:,+=@%".contains(c);
    if !b.is_empty() && b.iter().all(plain) {
        return b.to_vec();
    }
    let mut out = Vec::with_capacity(b.len() + 2);
    out.push(b'\'');
    for &c in b {
        if c == b'\'' {
            out.extend_from_slice(b"'\\''");
        } else {
            out.push(c);
        }
    }
    out.push(b'\'');
    out
}

/// `exe` and `args` as one shell command line (no trailing newline), every word [`shell_quote`]d.
pub fn trial_command_line(exe: &Path, args: &[OsString]) -> Vec<u8> {
    let mut line = shell_quote(exe.as_os_str());
    for a in args {
        line.push(b' ');
        line.extend(shell_quote(a));
    }
    line
}

/// What one finished trial gave.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TrialResult {
    pub index: usize,
    /// The child's exit code (0 ran, 1 fell, 2 bad input); `None` when it died by a signal or never started.
    pub exit_code: Option<i32>,
    pub fell: Option<bool>,
    /// s.
    pub fall_time_s: Option<f64>,
    /// Horizontal CoM travel, m (summary's `distance_m`, else |com_end − com_start| in x-y).
    pub distance_m: Option<f64>,
    /// Direction of travel, degrees from +x (summary's `heading_deg`, else atan2(Δy, Δx) when Δ ≥ 1 mm).
    pub heading_deg: Option<f64>,
    /// N m.
    pub peak_joint_torque_nm: Option<f64>,
    /// Wall time of the child process (start to exit), s; a collected trial that has no
    /// [`EXIT_FILE`] (run from a `--list` line) gives its summary's `wall_s` (the loop only).
    pub wall_s: f64,
    pub passed: Option<bool>,
    /// Why the trial gave no summary (first line of its stderr, or what went wrong).
    pub error: Option<String>,
}

impl TrialResult {
    /// A failure for the progress count: a fall, a non-zero exit, or an error.
    pub fn failed(&self) -> bool {
        self.exit_code != Some(0) || self.fell == Some(true) || self.error.is_some()
    }
}

/// Below this horizontal travel (m) no heading is computed.
pub const MIN_HEADING_DISTANCE: f64 = 1e-3;

fn finite(v: &serde_json::Value) -> Option<f64> {
    v.as_f64().filter(|x| x.is_finite())
}

fn xyz(v: &serde_json::Value) -> Option<[f64; 3]> {
    let a = v.as_array()?;
    if a.len() != 3 {
        return None;
    }
    Some([finite(&a[0])?, finite(&a[1])?, finite(&a[2])?])
}

/// Fill a result's figures from a summary.json value, leniently: missing or
/// non-finite fields stay `None`; `distance_m` defaults to
/// `hypot(Δx, Δy)` of `com_end − com_start` and `heading_deg` to
/// `atan2(Δy, Δx)` in degrees (only when that distance ≥ [`MIN_HEADING_DISTANCE`]).
pub fn read_summary(r: &mut TrialResult, s: &serde_json::Value) {
    r.fell = s["fell"].as_bool();
    r.fall_time_s = finite(&s["fall_time_s"]);
    r.peak_joint_torque_nm = finite(&s["peak_joint_torque_nm"]);
    r.passed = s["passed"].as_bool();
    let delta = match (xyz(&s["com_start"]), xyz(&s["com_end"])) {
        (Some(a), Some(b)) => Some([b[0] - a[0], b[1] - a[1]]),
        _ => None,
    };
    let dist = delta.map(|d| d[0].hypot(d[1]));
    r.distance_m = finite(&s["distance_m"]).or(dist);
    r.heading_deg = finite(&s["heading_deg"]).or_else(|| match (delta, dist) {
        (Some(d), Some(l)) if l >= MIN_HEADING_DISTANCE => Some(d[1].atan2(d[0]).to_degrees()),
        _ => None,
    });
}

/// How to run a sweep.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Trials at the same time (≥ 1).
    pub jobs: usize,
    /// Output folder (`results.csv`, `results.png`, `trials/NNN`).
    pub out: PathBuf,
    /// The `quadgait` binary to run trials with.
    pub exe: PathBuf,
    /// Set to stop: no new trial starts and running ones are killed.
    pub stop: Arc<AtomicBool>,
    /// Run only this shard's trials (`None`: all of them).
    pub shard: Option<Shard>,
}

/// What a sweep run gave.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepReport {
    /// Finished trials, by index.
    pub results: Vec<TrialResult>,
    /// Trials the run covered (the sweep's, or its shard's).
    pub total: usize,
    /// Stopped before every trial finished.
    pub interrupted: bool,
}

fn first_line(path: &Path) -> Option<String> {
    let text = std::fs::read_to_string(path).ok()?;
    let line = text.lines().map(str::trim).find(|l| !l.is_empty())?;
    Some(line.chars().take(300).collect())
}

/// The file a sweep writes into each trial folder once the trial's process has
/// ended (the trial itself writes `summary.json`): `{"exit_code": 0, "signal": null,
/// "wall_s": 1.234}`. [`collect`] rebuilds the trial's row from it.
pub const EXIT_FILE: &str = "exit.json";

/// How a trial's process ended, as recorded in [`EXIT_FILE`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProcessOutcome {
    /// Exit code; `None` when killed by a signal.
    pub exit_code: Option<i32>,
    /// The signal that killed it.
    pub signal: Option<i32>,
    /// Start to exit, s.
    pub wall_s: f64,
}

impl ProcessOutcome {
    fn json(&self) -> String {
        serde_json::json!({ "exit_code": self.exit_code, "signal": self.signal, "wall_s": self.wall_s }).to_string()
            + "\n"
    }

    /// `dir/exit.json`, or `None` when it is missing or not such a record.
    pub fn read(dir: &Path) -> Option<ProcessOutcome> {
        let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join(EXIT_FILE)).ok()?).ok()?;
        let int = |k: &str| v[k].as_i64().and_then(|c| i32::try_from(c).ok());
        Some(ProcessOutcome { exit_code: int("exit_code"), signal: int("signal"), wall_s: finite(&v["wall_s"])? })
    }

    /// What a trial's `summary.json` says its process did, for a trial run without the
    /// sweep (no [`EXIT_FILE`]): exit 1 when it fell or halted, else 0, as the `trial`
    /// command exits; the wall time is the summary's `wall_s` (0 when absent).
    pub fn from_summary(s: &serde_json::Value) -> ProcessOutcome {
        let stopped = s["fell"].as_bool() == Some(true) || !s["halted"].is_null();
        ProcessOutcome {
            exit_code: Some(i32::from(stopped)),
            signal: None,
            wall_s: finite(&s["wall_s"]).unwrap_or(0.0),
        }
    }

    fn text(&self) -> String {
        match (self.exit_code, self.signal) {
            (Some(c), _) => format!("trial ended with exit status {c}"),
            (None, Some(sig)) => format!("trial killed by signal {sig}"),
            (None, None) => "trial ended without an exit status".into(),
        }
    }
}

/// Trial `index`'s row from its folder `dir` and how its process ended: exit 0 or 1
/// reads `summary.json` (a missing `fell` then follows the exit code), any other end
/// takes the first line of `stderr.txt` as the error. The direct run and [`collect`]
/// both build rows here, so they agree. Paths in errors are relative to the sweep's
/// output folder (`trials/NNN/summary.json`), the same wherever the folder lies.
pub fn trial_result(index: usize, total: usize, dir: &Path, outcome: &ProcessOutcome) -> TrialResult {
    let mut r = TrialResult { index, exit_code: outcome.exit_code, wall_s: outcome.wall_s, ..TrialResult::default() };
    match outcome.exit_code {
        Some(0) | Some(1) => {
            let parsed = std::fs::read_to_string(dir.join("summary.json"))
                .map_err(|e| e.to_string())
                .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).map_err(|e| e.to_string()));
            match parsed {
                Ok(v) => read_summary(&mut r, &v),
                Err(e) => r.error = Some(format!("trials/{}/summary.json: {e}", trial_dir_name(index, total))),
            }
            if r.fell.is_none() && r.error.is_none() {
                r.fell = Some(outcome.exit_code == Some(1));
            }
        }
        _ => r.error = Some(first_line(&dir.join("stderr.txt")).unwrap_or_else(|| outcome.text())),
    }
    r
}

/// Run one trial as a child process; `None` when stopped before it finished.
fn run_child(sweep: &Sweep, t: &TrialSpec, opts: &RunOptions) -> Option<TrialResult> {
    use std::os::unix::process::{CommandExt, ExitStatusExt};
    let total = sweep.trials.len();
    let dir = opts.out.join("trials").join(trial_dir_name(t.index, total));
    let r = TrialResult { index: t.index, ..TrialResult::default() };
    let fail = |mut r: TrialResult, why: String| {
        r.error = Some(why);
        Some(r)
    };
    // A stale summary.json of an earlier run must not be read as this trial's.
    if dir.exists() {
        if let Err(e) = std::fs::remove_dir_all(&dir) {
            return fail(r, format!("cannot clear {}: {e}", dir.display()));
        }
    }
    if let Err(e) = std::fs::create_dir_all(&dir) {
        return fail(r, format!("cannot create {}: {e}", dir.display()));
    }
    let (stdout, stderr) = match (File::create(dir.join("stdout.txt")), File::create(dir.join("stderr.txt"))) {
        (Ok(a), Ok(b)) => (a, b),
        (Err(e), _) | (_, Err(e)) => return fail(r, format!("cannot create logs in {}: {e}", dir.display())),
    };
    let mut cmd = Command::new(&opts.exe);
    cmd.args(trial_args(&sweep.base, t, &dir, opts.jobs > 1)).stdin(Stdio::null()).stdout(stdout).stderr(stderr);
    // Own process group: a terminal's Ctrl-C reaches only the sweep, which decides what the children do.
    cmd.process_group(0);
    let t0 = Instant::now();
    let mut child = match cmd.spawn() {
        Ok(c) => c,
        Err(e) => return fail(r, format!("cannot start {}: {e}", opts.exe.display())),
    };
    let status = loop {
        if opts.stop.load(Ordering::SeqCst) {
            let _ = child.kill();
            let _ = child.wait();
            return None;
        }
        match child.try_wait() {
            Ok(Some(st)) => break st,
            Ok(None) => std::thread::sleep(Duration::from_millis(20)),
            Err(e) => {
                let _ = child.kill();
                let _ = child.wait();
                return fail(r, format!("waiting for the trial: {e}"));
            }
        }
    };
    let outcome =
        ProcessOutcome { exit_code: status.code(), signal: status.signal(), wall_s: t0.elapsed().as_secs_f64() };
    // For --collect; without it a collected row falls back on the summary (see the module doc).
    let record = dir.join(EXIT_FILE);
    if let Err(e) = std::fs::write(&record, outcome.json()) {
        eprintln!("quadgait sweep: {}: {e}", record.display());
    }
    Some(trial_result(t.index, total, &dir, &outcome))
}

fn describe(sweep: &Sweep, t: &TrialSpec) -> String {
    let parts: Vec<String> = sweep
        .keys
        .iter()
        .zip(&t.values)
        .filter_map(|(k, v)| v.as_ref().map(|v| format!("{k}={}", value_text(v))))
        .collect();
    parts.join(" ")
}

fn outcome_text(r: &TrialResult) -> String {
    if let Some(e) = &r.error {
        return format!("error: {e}");
    }
    let d = r.distance_m.map(|d| format!(", {d:.2} m")).unwrap_or_default();
    match (r.fell, r.fall_time_s) {
        (Some(true), Some(t)) => format!("fell at {t:.2} s{d}"),
        (Some(true), None) => format!("fell{d}"),
        _ => format!("ran{d}"),
    }
}

/// Least time between two rewrites of the partial results.csv during a run.
pub const PARTIAL_WRITE_PERIOD: Duration = Duration::from_secs(1);

/// Run every trial (or `opts.shard`'s; at most `opts.jobs` at a time) with a progress bar on
/// stderr (done/total, failures, ETA; one line per finished trial).
/// `opts.out/results.csv` is rewritten with the rows so far after a finished
/// trial (at most every [`PARTIAL_WRITE_PERIOD`]). Returns the finished trials by index.
pub fn run(sweep: &Sweep, opts: &RunOptions) -> SweepReport {
    let selected = sweep.selected(opts.shard);
    let total = selected.len();
    let jobs = opts.jobs.clamp(1, total.max(1));
    let pb = indicatif::ProgressBar::new(total as u64);
    if let Ok(style) = indicatif::ProgressStyle::with_template(
        "{elapsed_precise} [{wide_bar}] {pos}/{len} trials, {msg} failed, ETA {eta}",
    ) {
        pb.set_style(style);
    }
    pb.set_message("0");
    let next = AtomicUsize::new(0);
    let (tx, rx) = mpsc::channel::<TrialResult>();
    let mut results = Vec::with_capacity(total);
    std::thread::scope(|s| {
        for _ in 0..jobs {
            let tx = tx.clone();
            let (next, selected) = (&next, &selected);
            s.spawn(move || loop {
                if opts.stop.load(Ordering::SeqCst) {
                    break;
                }
                let i = next.fetch_add(1, Ordering::SeqCst);
                let Some(&t) = selected.get(i) else { break };
                match run_child(sweep, t, opts) {
                    Some(r) => {
                        if tx.send(r).is_err() {
                            break;
                        }
                    }
                    None => break,
                }
            });
        }
        drop(tx);
        let mut failures = 0usize;
        let mut last_write: Option<Instant> = None;
        for r in rx {
            failures += usize::from(r.failed());
            pb.set_message(failures.to_string());
            pb.inc(1);
            let line = format!(
                "[{}/{total}] trial {} {}: {}",
                results.len() + 1,
                trial_dir_name(r.index, total),
                sweep.trials.get(r.index).map(|t| describe(sweep, t)).unwrap_or_default(),
                outcome_text(&r)
            );
            if pb.is_hidden() {
                eprintln!("{line}");
            } else {
                pb.println(line);
            }
            results.push(r);
            // Keep results.csv current (at most once a second) so a sweep killed without Ctrl-C keeps its rows.
            if last_write.is_none_or(|t: Instant| t.elapsed() >= PARTIAL_WRITE_PERIOD) {
                let mut sorted = results.clone();
                sorted.sort_by_key(|r| r.index);
                let csv = opts.out.join("results.csv");
                if let Err(e) = std::fs::write(&csv, results_csv(sweep, &sorted)) {
                    pb.suspend(|| eprintln!("quadgait sweep: {}: {e}", csv.display()));
                }
                last_write = Some(Instant::now());
            }
        }
    });
    // The per-trial lines stay; the summary line follows.
    pb.finish_and_clear();
    results.sort_by_key(|r| r.index);
    let interrupted = results.len() < total;
    SweepReport { results, total, interrupted }
}

/// A CSV field: quoted (RFC 4180) when it holds a comma, quote or line break.
pub fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

fn opt_num(v: Option<f64>, digits: usize) -> String {
    v.filter(|x| x.is_finite()).map(|x| format!("{x:.digits$}")).unwrap_or_default()
}

fn opt_bool(v: Option<bool>) -> String {
    v.map(|b| b.to_string()).unwrap_or_default()
}

/// results.csv text: header `trial,<swept keys>,exit_status,fell,fall_time_s,
/// distance_m,heading_deg,peak_joint_torque_nm,wall_s[,passed],error`, then one
/// row per finished trial. Empty cells: unknown (a key a case leaves alone, a
/// figure the summary lacks); `exit_status` is the code, or `signal` when there is none.
pub fn results_csv(sweep: &Sweep, results: &[TrialResult]) -> String {
    let with_passed = results.iter().any(|r| r.passed.is_some());
    let mut head = vec!["trial".to_string()];
    head.extend(sweep.keys.iter().map(|k| csv_field(k)));
    for h in ["exit_status", "fell", "fall_time_s", "distance_m", "heading_deg", "peak_joint_torque_nm", "wall_s"] {
        head.push(h.into());
    }
    if with_passed {
        head.push("passed".into());
    }
    head.push("error".into());
    let mut text = head.join(",") + "\n";
    for r in results {
        let mut row = vec![trial_dir_name(r.index, sweep.trials.len())];
        let values = sweep.trials.get(r.index).map(|t| t.values.as_slice()).unwrap_or(&[]);
        for i in 0..sweep.keys.len() {
            row.push(values.get(i).and_then(|v| v.as_ref()).map(|v| csv_field(&value_text(v))).unwrap_or_default());
        }
        row.push(match r.exit_code {
            Some(c) => c.to_string(),
            None if r.error.is_some() && r.wall_s == 0.0 => String::new(),
            None => "signal".into(),
        });
        row.push(opt_bool(r.fell));
        row.push(opt_num(r.fall_time_s, 3));
        row.push(opt_num(r.distance_m, 4));
        row.push(opt_num(r.heading_deg, 2));
        row.push(opt_num(r.peak_joint_torque_nm, 2));
        row.push(format!("{:.3}", r.wall_s));
        if with_passed {
            row.push(opt_bool(r.passed));
        }
        row.push(csv_field(r.error.as_deref().unwrap_or("")));
        text.push_str(&row.join(","));
        text.push('\n');
    }
    text
}

/// A swept value as a plot coordinate: numbers as they are, booleans 0/1,
/// an array of numbers by its Euclidean norm (`push.force = [0, 300, 0]` → 300 N); else `None`.
pub fn plot_value(v: &toml::Value) -> Option<f64> {
    let x = match v {
        toml::Value::Integer(i) => *i as f64,
        toml::Value::Float(f) => *f,
        toml::Value::Boolean(b) => f64::from(u8::from(*b)),
        toml::Value::Array(a) if !a.is_empty() => {
            let mut s = 0.0;
            for e in a {
                let c = match e {
                    toml::Value::Integer(i) => *i as f64,
                    toml::Value::Float(f) => *f,
                    _ => return None,
                };
                s += c * c;
            }
            s.sqrt()
        }
        _ => return None,
    };
    x.is_finite().then_some(x)
}

/// The plot of a sweep: axes are the swept keys that take at least two
/// different numeric values (the first two of them; none: the trial number),
/// one point per finished trial that has a summary and a value on every axis.
pub fn sweep_plot(sweep: &Sweep, results: &[TrialResult]) -> quadgait_viz::SweepPlot {
    // Whether the items differ (false for none or one).
    fn varies<T: PartialEq>(mut it: impl Iterator<Item = T>) -> bool {
        let first = it.next();
        first.is_some() && it.any(|v| Some(v) != first)
    }
    let axes: Vec<usize> = (0..sweep.keys.len())
        .filter(|&k| {
            varies(sweep.trials.iter().filter_map(|t| t.values.get(k).and_then(Option::as_ref).and_then(plot_value)))
        })
        .take(2)
        .collect();
    // A vector key is plotted by its norm: say so on the axis.
    let label = |k: usize| {
        let vector = sweep.trials.iter().any(|t| matches!(t.values.get(k), Some(Some(toml::Value::Array(_)))));
        if vector {
            format!("|{}|", sweep.keys[k])
        } else {
            sweep.keys[k].clone()
        }
    };
    let keys: Vec<String> =
        if axes.is_empty() { vec!["trial".to_string()] } else { axes.iter().map(|&k| label(k)).collect() };
    let points: Vec<quadgait_viz::SweepPoint> = results
        .iter()
        .filter(|r| r.fell.is_some())
        .filter_map(|r| {
            let t = sweep.trials.get(r.index)?;
            let values: Option<Vec<f64>> = if axes.is_empty() {
                Some(vec![r.index as f64])
            } else {
                axes.iter().map(|&k| t.values.get(k).and_then(Option::as_ref).and_then(plot_value)).collect()
            };
            Some(quadgait_viz::SweepPoint {
                values: values?,
                distance: r.distance_m.unwrap_or(0.0),
                fell: r.fell == Some(true),
                passed: r.passed,
            })
        })
        .collect();
    let base = sweep.base.file_name().map(|n| n.to_string_lossy().to_string()).unwrap_or_default();
    let mut title = format!("sweep {} on {base}", sweep.name);
    // Keys that vary but are no axis share the plotted points: name them.
    let overlaid: Vec<&str> = (0..sweep.keys.len())
        .filter(|k| !axes.contains(k))
        .filter(|&k| varies(sweep.trials.iter().map(|t| t.values.get(k).cloned().flatten())))
        // A push map's force follows from its direction and impulse (the axes): it overlays nothing.
        .filter(|&k| !(sweep.push_map.is_some() && sweep.keys[k] == "push.force"))
        .map(|k| sweep.keys[k].as_str())
        .collect();
    if !overlaid.is_empty() && !axes.is_empty() {
        // At most two named: a title wider than the plot is cut off.
        let more = match overlaid.len() {
            n @ 3.. => format!(" and {} more", n - 2),
            _ => String::new(),
        };
        title.push_str(&format!(" ({}{more} overlaid)", overlaid[..overlaid.len().min(2)].join(", ")));
    }
    let missing = sweep.trials.len().saturating_sub(points.len());
    if missing > 0 {
        title.push_str(&format!(": {missing} of {} trials not drawn (no summary)", sweep.trials.len()));
    }
    quadgait_viz::SweepPlot { title, keys, points }
}

/// Write `dir/results.csv` and, when there is something to plot, `dir/results.png`.
/// A plot that cannot be drawn is reported on stderr, not an error.
pub fn write_results(sweep: &Sweep, report: &SweepReport, dir: &Path) -> Result<(), AppError> {
    std::fs::create_dir_all(dir).map_err(|source| AppError::Io { path: dir.to_path_buf(), source })?;
    let csv = dir.join("results.csv");
    std::fs::write(&csv, results_csv(sweep, &report.results)).map_err(|source| AppError::Io { path: csv, source })?;
    let plot = sweep_plot(sweep, &report.results);
    let png = dir.join("results.png");
    if plot.points.is_empty() {
        eprintln!("quadgait sweep: no trial gave a summary; {} not drawn", png.display());
    } else if let Err(e) = quadgait_viz::plot_sweep(&png, &plot) {
        eprintln!("quadgait sweep: {e}");
    }
    Ok(())
}

/// What [`collect`] found.
#[derive(Debug, Clone, PartialEq)]
pub struct Collected {
    /// A row for every trial of the sweep, by index; trials not found are rows that say so.
    pub report: SweepReport,
    /// The trials found in none of the folders (their rows' error says `not run`).
    pub missing: Vec<usize>,
}

/// Rebuild the rows of a whole sweep from the trial folders that runs wrote under
/// `dirs` (the `--out` folders of shards, of a direct run, or of `--list` lines).
///
/// Trial `i`'s row comes from the first of `dirs` (in the given order) whose
/// `trials/NNN/` holds [`EXIT_FILE`] or a readable `summary.json`:
/// - with `exit.json` (written by a direct or sharded run): [`trial_result`] from it and the
///   folder, as the direct run built the row, so the row is byte-identical to that run's;
/// - with only `summary.json` (a `--list` line run elsewhere): [`ProcessOutcome::from_summary`],
///   so `exit_status` is 1 for a fall or a halt and 0 otherwise, and `wall_s` is the summary's
///   (the trial's loop only); the other columns are what a direct run writes. A `--list` line
///   that failed before writing its summary (exit 2, e.g. an unreachable stance) leaves no
///   trace the sweep can read: it is collected as not run.
///
/// A trial found in none of them gets the row a direct run gives a trial that could not start
/// (no exit status, no figures, `wall_s` 0) with the error `not run: ...`, and is listed in
/// [`Collected::missing`].
pub fn collect(sweep: &Sweep, dirs: &[PathBuf]) -> Collected {
    let total = sweep.trials.len();
    let mut results = Vec::with_capacity(total);
    let mut missing = Vec::new();
    for t in &sweep.trials {
        let name = trial_dir_name(t.index, total);
        let mut empty_folder: Option<&Path> = None;
        let found = dirs.iter().find_map(|d| {
            let dir = d.join("trials").join(&name);
            let outcome = ProcessOutcome::read(&dir).or_else(|| {
                let text = std::fs::read_to_string(dir.join("summary.json")).ok()?;
                let v = serde_json::from_str::<serde_json::Value>(&text).ok()?;
                Some(ProcessOutcome::from_summary(&v))
            });
            if outcome.is_none() && dir.is_dir() && empty_folder.is_none() {
                empty_folder = Some(d);
            }
            outcome.map(|o| trial_result(t.index, total, &dir, &o))
        });
        results.push(found.unwrap_or_else(|| {
            missing.push(t.index);
            let why = match empty_folder {
                Some(d) => format!(
                    "not run: trials/{name} in {} holds neither {EXIT_FILE} nor a readable summary.json",
                    d.display()
                ),
                None => format!("not run: trials/{name} not found in the collected folders"),
            };
            TrialResult { index: t.index, error: Some(why), ..TrialResult::default() }
        }));
    }
    Collected { report: SweepReport { results, total, interrupted: false }, missing }
}

// ---------------------------------------------------------------------------------------------
// Push maps
// ---------------------------------------------------------------------------------------------

/// `[push_map] duration` when the table gives none, s.
pub const PUSH_MAP_DURATION: f64 = 0.1;

/// The swept keys (results.csv columns) of a `[push_map]` sweep, in order. The first two are
/// labels of the case, not scenario keys (no trial is given them); the other three are the
/// overrides every case passes.
pub const PUSH_MAP_KEYS: [&str; 5] =
    ["push_map.direction_deg", "push_map.impulse_ns", "push.start", "push.force", "push.duration"];

/// A checked `[push_map]` table: pushes on the base from every direction, at several onsets,
/// of increasing impulse (module doc).
#[derive(Debug, Clone, PartialEq)]
pub struct PushMap {
    /// World frame, degrees from +x counter-clockwise, in file order.
    pub directions_deg: Vec<f64>,
    /// Push start times, s, in file order.
    pub onsets: Vec<f64>,
    /// Impulses, N s, in file order (the map sorts them).
    pub impulses: Vec<f64>,
    /// How long each push lasts, s.
    pub duration: f64,
    /// A target impulse drawn as a dashed ring on push_map.png, N s.
    pub target_ns: Option<f64>,
}

impl PushMap {
    /// Check a raw table: non-empty lists of finite, distinct values; impulses > 0, onsets >= 0,
    /// duration > 0, target > 0; no two directions the same modulo 360 deg; at most [`MAX_TRIALS`]
    /// cases. Errors name the sweep file and the key (`push_map.impulses`, ...).
    fn from_raw(path: &Path, raw: RawPushMap) -> Result<PushMap, AppError> {
        let list = |name: &str, v: &[f64], min: f64, strict: bool| -> Result<(), AppError> {
            let key = format!("push_map.{name}");
            if v.is_empty() {
                return Err(invalid(path, &key, "empty list"));
            }
            for &x in v {
                let ok = x.is_finite() && if strict { x > min } else { x >= min };
                if !ok {
                    let rule = if min == f64::NEG_INFINITY {
                        "finite numbers".to_string()
                    } else {
                        format!("finite numbers {} {min}", if strict { ">" } else { ">=" })
                    };
                    return Err(invalid(path, &key, format!("must hold {rule}, got {x}")));
                }
            }
            let norm = |x: f64| if name == "directions_deg" { x.rem_euclid(360.0) } else { x };
            for (i, &a) in v.iter().enumerate() {
                if let Some(&b) = v[..i].iter().find(|&&b| norm(b) == norm(a)) {
                    let same = if b == a { String::new() } else { format!(" (as {b})") };
                    return Err(invalid(path, &key, format!("{a} is given twice{same}")));
                }
            }
            Ok(())
        };
        list("directions_deg", &raw.directions_deg, f64::NEG_INFINITY, false)?;
        list("onsets", &raw.onsets, 0.0, false)?;
        list("impulses", &raw.impulses, 0.0, true)?;
        if !(raw.duration.is_finite() && raw.duration > 0.0) {
            return Err(invalid(
                path,
                "push_map.duration",
                format!("must be a finite number > 0 (s), got {}", raw.duration),
            ));
        }
        if let Some(t) = raw.target_ns.filter(|t| !(t.is_finite() && *t > 0.0)) {
            return Err(invalid(path, "push_map.target_ns", format!("must be a finite number > 0 (N s), got {t}")));
        }
        let n = raw.directions_deg.len().checked_mul(raw.onsets.len()).and_then(|n| n.checked_mul(raw.impulses.len()));
        if n.is_none_or(|n| n > MAX_TRIALS) {
            return Err(invalid(path, "push_map", format!("the push map has more than {MAX_TRIALS} trials")));
        }
        Ok(PushMap {
            directions_deg: raw.directions_deg,
            onsets: raw.onsets,
            impulses: raw.impulses,
            duration: raw.duration,
            target_ns: raw.target_ns,
        })
    }

    /// Number of cases: directions x onsets x impulses.
    pub fn trials(&self) -> usize {
        self.directions_deg.len() * self.onsets.len() * self.impulses.len()
    }

    /// The trial index of direction `d`, onset `o`, impulse `i` (indices into the lists):
    /// the direction varies slowest, the impulse fastest.
    pub fn index(&self, d: usize, o: usize, i: usize) -> usize {
        (d * self.onsets.len() + o) * self.impulses.len() + i
    }

    /// `push.force` of a push of `impulse_ns` toward `direction_deg`: `[F cos d, F sin d, 0]` with
    /// `F = impulse / duration` (N), each component rounded to 1e-6 N (so 90 deg gives an x of 0,
    /// not 6e-15) and never -0.
    pub fn force(&self, direction_deg: f64, impulse_ns: f64) -> [f64; 3] {
        let f = impulse_ns / self.duration;
        let (s, c) = direction_deg.to_radians().sin_cos();
        let round = |x: f64| {
            let r = (x * 1e6).round() / 1e6;
            r + 0.0
        };
        [round(f * c), round(f * s), 0.0]
    }
}

/// What one push-map trial says about its push.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PushOutcome {
    /// Ran to its end without falling or halting (exit status 0); the verdict (slip, distance) is
    /// results.csv's `passed`, not asked here: a push that makes the feet slide is survived.
    Survived,
    /// The summary says it fell.
    Fell,
    /// Did not fall, but the controller halted or the trial failed to run to its end.
    Halted,
    /// No summary to judge: not found by `--collect`, not run (Ctrl-C), or a trial that could not
    /// start or died without writing one. Never counted as survived, nor as a fall.
    Missing,
}

impl PushOutcome {
    /// The outcome of a trial's row (`None`: no row at all): `fell` false, exit status 0 and no
    /// error is survived.
    pub fn of(r: Option<&TrialResult>) -> PushOutcome {
        let Some(r) = r else { return PushOutcome::Missing };
        match r.fell {
            None => PushOutcome::Missing,
            Some(true) => PushOutcome::Fell,
            Some(false) if r.error.is_none() && r.exit_code == Some(0) => PushOutcome::Survived,
            Some(false) => PushOutcome::Halted,
        }
    }

    /// `survived`, `fell`, `halted`, `missing`.
    pub fn as_str(&self) -> &'static str {
        match self {
            PushOutcome::Survived => "survived",
            PushOutcome::Fell => "fell",
            PushOutcome::Halted => "halted",
            PushOutcome::Missing => "missing",
        }
    }
}

/// The largest impulse such that it and every smaller impulse passed, from `(impulse, outcome)`
/// pairs of one direction and onset in any order: 0 when the smallest did not pass; `None` when a
/// [`PushOutcome::Missing`] trial comes before the first one that did not pass (the maximum is not
/// known). A pass above a failure does not count: a fall at 20 N s with passes at 10 and 30 N s gives 10.
pub fn max_impulse_survived(outcomes: &[(f64, PushOutcome)]) -> Option<f64> {
    let mut sorted = outcomes.to_vec();
    sorted.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut best = 0.0;
    for (impulse, o) in sorted {
        match o {
            PushOutcome::Survived => best = impulse,
            PushOutcome::Fell | PushOutcome::Halted => return Some(best),
            PushOutcome::Missing => return None,
        }
    }
    Some(best)
}

/// One row of push_map.csv: a direction and an onset.
#[derive(Debug, Clone, PartialEq)]
pub struct PushMapRow {
    pub direction_deg: f64,
    pub onset_s: f64,
    /// [`max_impulse_survived`] over this direction's and onset's impulses, N s.
    pub max_impulse_survived_ns: Option<f64>,
    /// The least `max_impulse_survived_ns` over the direction's onsets (`None` when one of them is unknown), N s.
    pub all_onsets_ns: Option<f64>,
    /// The smallest impulse that fell or failed, and which.
    pub first_failure: Option<(f64, PushOutcome)>,
    /// The trials of this direction and onset that are [`PushOutcome::Missing`] (indices).
    pub missing: Vec<usize>,
}

/// The push map of a `[push_map]` sweep from its rows (any subset, by index; a trial without a
/// row is missing): one row per direction and onset, in case order. Empty for other sweeps.
pub fn push_map_rows(sweep: &Sweep, results: &[TrialResult]) -> Vec<PushMapRow> {
    let Some(pm) = &sweep.push_map else { return Vec::new() };
    let mut by_index: Vec<Option<&TrialResult>> = vec![None; sweep.trials.len()];
    for r in results {
        if let Some(slot) = by_index.get_mut(r.index) {
            *slot = Some(r);
        }
    }
    let mut rows = Vec::with_capacity(pm.directions_deg.len() * pm.onsets.len());
    for (d, &direction_deg) in pm.directions_deg.iter().enumerate() {
        let first = rows.len();
        for (o, &onset_s) in pm.onsets.iter().enumerate() {
            let outcomes: Vec<(f64, PushOutcome)> = pm
                .impulses
                .iter()
                .enumerate()
                .map(|(i, &imp)| (imp, PushOutcome::of(by_index.get(pm.index(d, o, i)).copied().flatten())))
                .collect();
            let mut missing: Vec<usize> = (0..pm.impulses.len())
                .filter(|&i| outcomes[i].1 == PushOutcome::Missing)
                .map(|i| pm.index(d, o, i))
                .collect();
            missing.sort_unstable();
            let first_failure = outcomes
                .iter()
                .filter(|(_, o)| matches!(o, PushOutcome::Fell | PushOutcome::Halted))
                .min_by(|a, b| a.0.total_cmp(&b.0))
                .copied();
            rows.push(PushMapRow {
                direction_deg,
                onset_s,
                max_impulse_survived_ns: max_impulse_survived(&outcomes),
                all_onsets_ns: None,
                first_failure,
                missing,
            });
        }
        let all =
            rows[first..].iter().map(|r| r.max_impulse_survived_ns).try_fold(f64::INFINITY, |m, x| x.map(|x| m.min(x)));
        for r in &mut rows[first..] {
            r.all_onsets_ns = all;
        }
    }
    rows
}

/// A number as push_map.csv writes it: Rust's shortest exact form (`45`, `6.3`, `0.1`).
fn short_num(x: f64) -> String {
    format!("{}", x + 0.0)
}

/// push_map.csv text: header `direction_deg,onset_s,max_impulse_survived_ns,all_onsets_ns,
/// first_failure_ns,first_failure,missing`, one row per direction and onset. An empty maximum is
/// unknown (a missing trial below the first failure); `missing` names the missing trials
/// (`trials/NNN`, space-separated).
pub fn push_map_csv(sweep: &Sweep, rows: &[PushMapRow]) -> String {
    let mut text =
        "direction_deg,onset_s,max_impulse_survived_ns,all_onsets_ns,first_failure_ns,first_failure,missing\n"
            .to_string();
    let total = sweep.trials.len();
    for r in rows {
        let opt = |v: Option<f64>| v.map(short_num).unwrap_or_default();
        let missing: Vec<String> = r.missing.iter().map(|&i| trial_dir_name(i, total)).collect();
        let cells = [
            short_num(r.direction_deg),
            short_num(r.onset_s),
            opt(r.max_impulse_survived_ns),
            opt(r.all_onsets_ns),
            opt(r.first_failure.map(|f| f.0)),
            r.first_failure.map(|f| f.1.as_str().to_string()).unwrap_or_default(),
            missing.join(" "),
        ];
        text.push_str(&cells.join(","));
        text.push('\n');
    }
    text
}

/// The polar plot of a push map: one line per onset, the minimum over onsets, rings at the
/// sweep's impulses, the target ring. `None` for a sweep without `[push_map]`.
pub fn push_map_plot(sweep: &Sweep, rows: &[PushMapRow]) -> Option<quadgait_viz::PushMapPlot> {
    let pm = sweep.push_map.as_ref()?;
    let no = pm.onsets.len();
    let radius = |o: usize| -> Vec<Option<f64>> {
        (0..pm.directions_deg.len()).map(|d| rows.get(d * no + o).and_then(|r| r.max_impulse_survived_ns)).collect()
    };
    let series = (0..no)
        .map(|o| quadgait_viz::PushMapSeries {
            label: format!("push at {} s", short_num(pm.onsets[o])),
            radii: radius(o),
        })
        .collect();
    let all = quadgait_viz::PushMapSeries {
        label: "every onset (least)".into(),
        radii: (0..pm.directions_deg.len()).map(|d| rows.get(d * no).and_then(|r| r.all_onsets_ns)).collect(),
    };
    let mut rings = pm.impulses.clone();
    rings.sort_by(f64::total_cmp);
    let base = sweep.base.file_name().map(|n| n.to_string_lossy().to_string()).unwrap_or_default();
    let mut title =
        format!("{} on {base}: largest impulse survived [N s], pushes of {} s", sweep.name, short_num(pm.duration));
    let missing: usize = rows.iter().map(|r| r.missing.len()).sum();
    if missing > 0 {
        title.push_str(&format!(", {missing} of {} trials missing", sweep.trials.len()));
    }
    Some(quadgait_viz::PushMapPlot {
        title,
        directions_deg: pm.directions_deg.clone(),
        series,
        all,
        rings,
        target_ns: pm.target_ns,
    })
}

/// For a `[push_map]` sweep (else nothing): write `dir/push_map.csv` and `dir/push_map.png` from
/// the rows (`results`, by index: a direct run's finished trials or [`collect`]'s rows) and print
/// the least impulse over the onsets per direction. A plot that cannot be drawn is reported on
/// stderr, not an error.
pub fn write_push_map(sweep: &Sweep, results: &[TrialResult], dir: &Path) -> Result<(), AppError> {
    let Some(pm) = &sweep.push_map else { return Ok(()) };
    std::fs::create_dir_all(dir).map_err(|source| AppError::Io { path: dir.to_path_buf(), source })?;
    let rows = push_map_rows(sweep, results);
    let csv = dir.join("push_map.csv");
    std::fs::write(&csv, push_map_csv(sweep, &rows)).map_err(|source| AppError::Io { path: csv.clone(), source })?;
    if let Some(plot) = push_map_plot(sweep, &rows) {
        let png = dir.join("push_map.png");
        if let Err(e) = quadgait_viz::plot_push_map(&png, &plot) {
            eprintln!("quadgait sweep: {e}");
        }
    }
    let no = pm.onsets.len();
    let per_dir: Vec<String> = pm
        .directions_deg
        .iter()
        .enumerate()
        .map(|(d, &deg)| {
            let v = rows.get(d * no).and_then(|r| r.all_onsets_ns).map(short_num).unwrap_or_else(|| "?".into());
            format!("{} deg {v}", short_num(deg))
        })
        .collect();
    let target = match pm.target_ns {
        Some(t) => {
            let met = (0..pm.directions_deg.len())
                .filter(|&d| rows.get(d * no).and_then(|r| r.all_onsets_ns).is_some_and(|v| v >= t))
                .count();
            format!("; target {} N s met in {met} of {} directions", short_num(t), pm.directions_deg.len())
        }
        None => String::new(),
    };
    println!(
        "push map, largest impulse survived at every onset (N s): {}{target}; {}",
        per_dir.join(", "),
        csv.display()
    );
    let missing: Vec<usize> = rows.iter().flat_map(|r| r.missing.iter().copied()).collect();
    if !missing.is_empty() {
        eprintln!(
            "quadgait sweep: push map: {} of {} trials missing (no summary; never counted as a pass); \
             a maximum they leave open is empty in push_map.csv",
            missing.len(),
            sweep.trials.len()
        );
    }
    Ok(())
}

/// The flags of `quadgait sweep` (see `quadgait sweep --help`).
#[derive(Debug, Clone, Default)]
pub struct SweepCommand {
    /// The sweep file.
    pub sweep: PathBuf,
    /// `--jobs N`: trials at the same time (default: the cores). With `--list`, `--jobs 1`
    /// leaves `--set runtime.spin_wait=false` off the lines (they will run one at a time).
    pub jobs: Option<usize>,
    /// `--out DIR` (default `out/sweep_<name>`): the run's folder; with `--list`, the folder
    /// the printed lines write into; with `--collect`, where results.csv and results.png go.
    pub out: Option<PathBuf>,
    /// `--shard K/N`: run or list only that shard's trials ([`Shard`]).
    pub shard: Option<String>,
    /// `--list`: print the command lines, run nothing.
    pub list: bool,
    /// `--collect DIR...`: rebuild the results from these folders, run nothing ([`collect`]).
    pub collect: Vec<PathBuf>,
}

/// The `quadgait sweep` command: load and validate (exit 2 on bad input, nothing written),
/// then one of
/// - run (the whole sweep, or `--shard K/N`'s trials), with Ctrl-C handling, and write the
///   results: exit 0 when every trial ran (whatever it did), [`EXIT_INTERRUPTED`] when stopped by Ctrl-C;
/// - `--list`: print one shell command line per trial on stdout, exit 0;
/// - `--collect DIR...`: write the results from the folders, exit 1 when a trial is in none of them, else 0.
pub fn cli(cmd: &SweepCommand) -> ExitCode {
    match cli_inner(cmd) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("quadgait: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}

fn cli_inner(cmd: &SweepCommand) -> Result<ExitCode, AppError> {
    let path = cmd.sweep.as_path();
    // Flags first: a bad one fails before anything is read or written.
    let shard = cmd.shard.as_deref().map(Shard::parse).transpose()?;
    if cmd.jobs == Some(0) {
        return Err(AppError::Input { key: "--jobs".into(), reason: "must be at least 1".into() });
    }
    if !cmd.collect.is_empty() {
        if cmd.list || shard.is_some() || cmd.jobs.is_some() {
            return Err(AppError::Input {
                key: "--collect".into(),
                reason: "runs nothing: it takes no --list, --shard or --jobs".into(),
            });
        }
        // No validation against the base scenario: collecting needs only the sweep's trials and
        // keys, so it also works where the base scenario is not (results copied home).
        let sweep = Sweep::parse_file(path)?;
        return collect_cli(&sweep, &cmd.collect, &out_dir(&sweep, cmd.out.as_deref()));
    }
    let sweep = Sweep::load(path)?;
    let out = out_dir(&sweep, cmd.out.as_deref());
    let exe = std::env::current_exe().map_err(|source| AppError::Io { path: PathBuf::from("current_exe"), source })?;
    if cmd.list {
        return list_cli(&sweep, shard, &out, &exe, cmd.jobs != Some(1));
    }
    let jobs = cmd.jobs.unwrap_or_else(|| std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1));
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    // First Ctrl-C: stop cleanly; a second one while stopping: leave at once.
    if let Err(e) = ctrlc::set_handler(move || {
        if flag.swap(true, Ordering::SeqCst) {
            std::process::exit(i32::from(EXIT_INTERRUPTED));
        }
    }) {
        eprintln!("quadgait sweep: Ctrl-C handler not installed ({e}); Ctrl-C will not keep finished rows");
    }
    let part = match shard {
        Some(s) => format!("shard {s}: {} of {}", sweep.selected(shard).len(), sweep.trials.len()),
        None => sweep.trials.len().to_string(),
    };
    println!(
        "{}: {part} trials of {} with {jobs} job(s); outputs in {}",
        path.display(),
        sweep.base.display(),
        out.display()
    );
    let opts = RunOptions { jobs, out: out.clone(), exe, stop, shard };
    let report = run(&sweep, &opts);
    write_results(&sweep, &report, &out)?;
    println!(
        "{} of {} trials finished: {}; {}",
        report.results.len(),
        report.total,
        tally(&report.results),
        out.join("results.csv").display()
    );
    // A shard holds only its share of the map: --collect of the shards writes it whole.
    match shard {
        None => write_push_map(&sweep, &report.results, &out)?,
        Some(s) if sweep.push_map.is_some() => {
            println!("shard {s}: push_map.csv and push_map.png are written by --collect of every shard's folder")
        }
        Some(_) => {}
    }
    if report.interrupted {
        println!("interrupted: {} trial(s) not run or killed", report.total - report.results.len());
        return Ok(ExitCode::from(EXIT_INTERRUPTED));
    }
    Ok(ExitCode::SUCCESS)
}

/// `--out`, else `out/sweep_<name>`.
fn out_dir(sweep: &Sweep, out: Option<&Path>) -> PathBuf {
    out.map(Path::to_path_buf).unwrap_or_else(|| Path::new("out").join(format!("sweep_{}", sweep.name)))
}

/// `N fell, M failed to run` of some rows.
fn tally(results: &[TrialResult]) -> String {
    let fell = results.iter().filter(|r| r.fell == Some(true)).count();
    let errors = results.iter().filter(|r| r.error.is_some() || r.exit_code.is_none_or(|c| c > 1)).count();
    format!("{fell} fell, {errors} failed to run")
}

/// `--list`: one line per selected trial on stdout and nothing else, so the output can be
/// fed as it is to GNU parallel, `sh` or a job array. Every path is absolute
/// (the binary, the base scenario, the trial folder), so a line means the same from any
/// working folder. A closed stdout (`| head`) ends the listing quietly.
fn list_cli(
    sweep: &Sweep,
    shard: Option<Shard>,
    out: &Path,
    exe: &Path,
    share_cores: bool,
) -> Result<ExitCode, AppError> {
    let abs = |p: &Path| std::path::absolute(p).map_err(|source| AppError::Io { path: p.to_path_buf(), source });
    let (base, out) = (abs(&sweep.base)?, abs(out)?);
    let mut stdout = std::io::stdout().lock();
    for t in sweep.selected(shard) {
        let dir = out.join("trials").join(trial_dir_name(t.index, sweep.trials.len()));
        let mut line = trial_command_line(exe, &trial_args(&base, t, &dir, share_cores));
        line.push(b'\n');
        match stdout.write_all(&line) {
            Ok(()) => {}
            Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => return Ok(ExitCode::SUCCESS),
            Err(source) => return Err(AppError::Io { path: PathBuf::from("stdout"), source }),
        }
    }
    match stdout.flush() {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(AppError::Io { path: "stdout".into(), source: e }),
        _ => Ok(ExitCode::SUCCESS),
    }
}

/// Most trial names a "not run" message spells out.
const MISSING_NAMED: usize = 20;

/// `--collect`: every folder must exist (a typo is bad input, exit 2); writes the results
/// into `out`; exit 1 with one line naming the trials found nowhere, else 0.
fn collect_cli(sweep: &Sweep, dirs: &[PathBuf], out: &Path) -> Result<ExitCode, AppError> {
    if let Some(d) = dirs.iter().find(|d| !d.is_dir()) {
        return Err(AppError::Input { key: "--collect".into(), reason: format!("{}: no such folder", d.display()) });
    }
    let c = collect(sweep, dirs);
    write_results(sweep, &c.report, out)?;
    let total = sweep.trials.len();
    let mut was_found = vec![true; total];
    for &i in &c.missing {
        was_found[i] = false;
    }
    let found: Vec<TrialResult> = c.report.results.iter().filter(|r| was_found[r.index]).cloned().collect();
    println!(
        "{}: collected {} of {total} trials from {} folder(s): {}; {}",
        sweep.source.display(),
        found.len(),
        dirs.len(),
        tally(&found),
        out.join("results.csv").display()
    );
    write_push_map(sweep, &c.report.results, out)?;
    if c.missing.is_empty() {
        return Ok(ExitCode::SUCCESS);
    }
    let mut names: Vec<String> = c.missing.iter().take(MISSING_NAMED).map(|&i| trial_dir_name(i, total)).collect();
    if c.missing.len() > MISSING_NAMED {
        names.push(format!("and {} more", c.missing.len() - MISSING_NAMED));
    }
    let folders: Vec<String> = dirs.iter().map(|d| d.display().to_string()).collect();
    eprintln!(
        "quadgait sweep: {} of {total} trials not run (in none of {}): {}",
        c.missing.len(),
        folders.join(", "),
        names.join(", ")
    );
    Ok(ExitCode::from(1))
}
