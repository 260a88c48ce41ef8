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
//! - `--collect DIR...` ([`collect`]) rebuilds `results.csv` and `results.png` from the
//!   trial folders under the given folders, as a direct run of the whole sweep
//!   would have written them.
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
        let (keys, trials) = match (raw.grid, raw.case.is_empty()) {
            (Some(_), false) => return Err(invalid(path, "case", "use either [grid] or [[case]], not both")),
            (None, true) => return Err(invalid(path, "grid", "a sweep needs a [grid] table or [[case]] entries")),
            (Some(grid), true) => Self::expand_grid(path, grid, &raw.set)?,
            (None, false) => Self::expand_cases(path, &raw.case, &raw.set)?,
        };
        Ok(Sweep { source: path.to_path_buf(), name, base, keys, trials })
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
            if let Err(e) = Scenario::from_str_with(&text, &self.base, &t.set) {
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

/// The arguments (after the binary) of trial `t`'s process, writing into `dir`:
/// `trial BASE --set KEY=VALUE... --out DIR`, then `--set runtime.spin_wait=false`
/// when `share_cores` (several trials at once: their planner threads block instead
/// of polling; a thread-layout key that changes wall times, not figures).
/// The direct run spawns exactly these, and `--list` prints exactly these.
pub fn trial_args(base: &Path, t: &TrialSpec, dir: &Path, share_cores: bool) -> Vec<OsString> {
    let mut args: Vec<OsString> = vec!["trial".into(), base.into()];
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
            })
        })
        .collect();
    let base = sweep.base.file_name().map(|n| n.to_string_lossy().to_string()).unwrap_or_default();
    let mut title = format!("sweep {} on {base}", sweep.name);
    // Keys that vary but are no axis share the plotted points: name them.
    let overlaid: Vec<&str> = (0..sweep.keys.len())
        .filter(|k| !axes.contains(k))
        .filter(|&k| varies(sweep.trials.iter().map(|t| t.values.get(k).cloned().flatten())))
        .map(|k| sweep.keys[k].as_str())
        .collect();
    if !overlaid.is_empty() && !axes.is_empty() {
        title.push_str(&format!(" ({} overlaid)", overlaid.join(", ")));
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
