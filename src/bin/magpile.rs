//! `magpile`: the command-line program.
//!
//! * `magpile` (no arguments) — the quick default: the paper's set (a) at f = 0, at the paper's
//!   insertion rate, 800 insertions onto the built-in steady pile (about a minute; results in
//!   `./magpile-quick`); prints particles, outflow, angle of
//!   repose, roughness.
//! * `magpile run [options]` — one simulation with the paper's defaults (12000 insertions),
//!   every model parameter settable, results in `--out DIR`.
//! * `magpile surface [--alpha A] [--mode general|regularized] FILE` — the surface analysis
//!   of a snapshot from any code ("x y r" per line), as JSON.
//! * `magpile bench [--f F] [--pile FILE] [--steps N] [--json] ...` — the speed benchmark on
//!   the committed steady piles (ns per particle-step), the same as `examples/bench.rs`.
//!
//! Std only: arguments and JSON are handled by hand so the library keeps its dependencies.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::io::{IsTerminal, Write};
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

#[path = "../cli/bench.rs"]
mod bench;
#[path = "../cli/flow.rs"]
mod flow;
#[path = "../cli/plot.rs"]
mod plot;
#[path = "../cli/report.rs"]
mod report;
#[path = "../cli/series.rs"]
mod series;

use bench::peak_rss_mib;
use magpile::measure::steady_state::{SteadyState, SurfaceAverages, SurfaceSample};
use series::{Mark, RunSeries};

use magpile::measure::alpha_shape::{default_alpha, AlphaMode, AlphaShape};
use magpile::measure::statistics::average_avalanche_flow;
use magpile::measure::surface::{
    measure_surface, PileGeometry, SurfaceInput, SurfaceMeasurement, SurfaceOptions,
};
use magpile::measure::Disk;
use magpile::observe::{ObserverOptions, PileObserver, Snapshot};
use magpile::{Config, PaperSet, World};

const USAGE: &str = "\
magpile — 2-D DEM of piles of magnetized grains (Fazekas, Kertész, Wolf, PRE 71, 061303, 2005)

USAGE
  magpile                         quick default: set (a), f = 0, 800 insertions onto the built-in
                                  steady pile (about a minute); results in ./magpile-quick
  magpile run [OPTIONS]           one simulation (paper defaults: set a, f 0, 12000 insertions)
  magpile sweep --f 0,2,4 --sets a,b --seeds 1,2 --out DIR [--jobs N] [run options]
                                  one run per combination, in the order given, N at a time
                                  (default: all cores); runs with a summary.json already in
                                  DIR are skipped, and so are runs another process is making
                                  (two sweeps may share DIR)
  magpile report SWEEP_DIR... [--out DIR]
                                  the paper's figures (SVG) and report.md from one sweep
                                  folder or several (a run in two folders is an error;
                                  several folders need --out)
  magpile status DIR...           the state of every run under DIR (or of DIR itself): done,
                                  running (and by which process), stopped with a checkpoint to
                                  resume from, or a stale lock; steps reached of the run's total
  magpile flow [--from STEP] [--to STEP] [--parts N] [--corner-width W] [--json] RUN_DIR...
                                  a run's average avalanche flow from its outflow.csv (also
                                  while it runs): readings (A) 1/slope of <tau>(s), (B)
                                  sum(s-1)/sum(tau), (C) sum(s)/sum(tau), over the avalanches
                                  starting at or after --from and before --to (default: from
                                  the steady state's start, or over the whole record; a run
                                  not finished leaves out its last avalanche), (B) in N parts
                                  of equal step width [3], and the outlet corner: the frozen
                                  grains of final.txt (of checkpoint.bin for a run not
                                  finished) within W mean diameters of the bottom's end [3];
                                  --json: the same as a JSON array, an object per RUN_DIR
  magpile surface [--alpha A] [--mode general|regularized] [--bottom-length L] [--svg OUT] FILE
                                  surface analysis of a snapshot file, JSON on stdout
  magpile bench [--f F] [--pile FILE] [--steps N] [--repeats R] [--refresh K] [--json] ...
                                  speed benchmark on a committed steady pile (f = 0, 6, 25):
                                  ns per particle-step, dipole pairs, peak memory, CPU
                                  (`magpile bench --help` for its options)
  magpile help                    this text

RUN OPTIONS
  --f F               interparticle force ratio f (dimensionless, >= 0)         [0]
  --set a|b|c         paper set: a fired, b gentle, c fired + 4 % side walls    [a]
  --insertions N      grains to insert, one every --interval steps             [12000]
  --interval N        steps between insertions                                  [3000]
  --seed S            random seed                                               [1]
  --pile FILE         start from these grains instead of an empty box: `#` lines, then
                      `x y vx vy omega diameter frozen` (SI) per grain, or builtin:f0,
                      builtin:f6, builtin:f25 (the steady piles of benches/data, set a)
  --out DIR           write summary.json (last, when the run is complete), config.txt,
                      counts.csv, surface.csv, outflow.csv (appended as the run goes),
                      avalanches.csv, final.txt and pile.svg into DIR; DIR/lock holds the
                      running process's id (a second run into DIR is refused, exit 2, and
                      so is a DIR holding a finished run's summary.json) and
                      DIR/progress.txt its step and recent rate every 30 s (`magpile
                      status` reads them for the time left; removed when the run is
                      complete)
  --sample-interval N steps between surface samples                             [500]
  --extra-steps N     steps to run after the last insertion                     [0]
  --param NAME=VALUE  set any model parameter of magpile::Config by name (SI units), e.g.
                      --param time_step=2.5e-6 --param friction_wall=0.5
                      (names: see `magpile run --list-params`)
  --list-params       print every parameter with its default and exit
  --snapshot-every N  append a snapshot to DIR/snapshots.dump every N steps (LAMMPS text dump:
                      id type x y z radius vx vy omega frozen; OVITO and ParaView read it)  [0]
  --checkpoint-every N  write DIR/checkpoint.bin every N steps (atomically)     [1000000]
                      a run whose DIR holds a checkpoint and no summary.json resumes from
                      it and gives bit-identical results; 0 disables
  --quiet             no progress output

ENVIRONMENT
  MAGPILE_SIMD=scalar|avx2  run the dipole pass on a narrower instruction set than the CPU's
                      widest (same bits; for timing other machines). Another value: exit 2.

Exit codes: 0 success, 1 simulation error, 2 bad usage or malformed input.
";

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if let Err(m) = magpile::check_simd_request() {
        eprintln!("magpile: {m}; refusing to run on a path that was not asked for");
        return ExitCode::from(2);
    }
    let result = match args.first().map(String::as_str) {
        None => quick_default(),
        // `magpile COMMAND --help` (or -h) anywhere among a command's arguments: the usage,
        // which covers every command, instead of an "unknown option" error.
        Some("run" | "surface" | "sweep" | "report" | "status" | "flow")
            if args[1..].iter().any(|a| a == "--help" || a == "-h") =>
        {
            print!("{USAGE}");
            Ok(())
        }
        Some("bench") if args[1..].iter().any(|a| a == "--help" || a == "-h") => {
            print!("{BENCH_USAGE}");
            Ok(())
        }
        Some("bench") => bench_command(&args[1..]),
        Some("run") => run(&args[1..]),
        Some("surface") => surface(&args[1..]),
        Some("sweep") => sweep(&args[1..]),
        Some("report") => report_command(&args[1..]),
        Some("status") => status_command(&args[1..]),
        Some("flow") => flow_command(&args[1..]),
        Some("help" | "--help" | "-h") => {
            print!("{USAGE}");
            Ok(())
        }
        Some("--version" | "-V") => {
            println!("magpile {}", env!("CARGO_PKG_VERSION"));
            Ok(())
        }
        Some(other) => Err(Failure::Usage(format!("unknown command `{other}`"))),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(Failure::Usage(m)) => {
            eprintln!("magpile: {m}\n(run `magpile help` for usage)");
            ExitCode::from(2)
        }
        Err(Failure::Input(m) | Failure::Busy(m)) => {
            eprintln!("magpile: {m}");
            ExitCode::from(2)
        }
        Err(Failure::Run(m)) => {
            eprintln!("magpile: {m}");
            ExitCode::from(1)
        }
    }
}

enum Failure {
    Usage(String),
    Input(String),
    Run(String),
    /// The run directory is in use by another live process (its `lock` file).
    Busy(String),
}

impl From<magpile::Error> for Failure {
    fn from(e: magpile::Error) -> Self {
        Failure::Run(e.to_string())
    }
}

// ---------------------------------------------------------------------------------------
// run

struct RunOptions {
    cfg: Config,
    set: char,
    out: Option<PathBuf>,
    sample_interval: u64,
    extra_steps: u64,
    quiet: bool,
    /// Steps between checkpoints written to `out/checkpoint.bin` (0: none).
    checkpoint_every: u64,
    /// Steps between snapshots appended to `out/snapshots.dump` (0: none).
    snapshot_every: u64,
    /// Leave a directory whose run is finished (has a summary.json) alone (sweeps).
    skip_finished: bool,
    /// Other runs share this process at the same time (a sweep with several jobs): the peak
    /// memory in the summary is then the process's, not this run's.
    shared_process: bool,
    /// The grains the run starts from (`--pile`), with the name of their source; `None`: an
    /// empty box.
    initial: Option<(String, Vec<magpile::ParticleState>)>,
}

fn parse_run(args: &[String]) -> Result<Option<RunOptions>, Failure> {
    let mut f = 0.0;
    let mut set = 'a';
    let mut params: Vec<(String, String)> = Vec::new();
    let mut insertions = None;
    let mut interval = None;
    let mut seed = None;
    let mut out = None;
    let mut sample_interval = 500;
    let mut extra_steps = 0;
    let mut quiet = false;
    let mut checkpoint_every = 1_000_000;
    let mut snapshot_every = 0;
    let mut initial = None;
    let mut args = ArgWalk::new(args);
    while let Some(a) = args.next_arg() {
        match a {
            "--f" => f = args.number(a)?,
            "--pile" => {
                let v = args.value(a)?;
                let grains = match v.strip_prefix("builtin:f") {
                    Some(pf) => pf
                        .parse::<f64>()
                        .ok()
                        .and_then(|pf| bench::committed_pile(pf).ok())
                        .ok_or_else(|| {
                            Failure::Usage(format!(
                                "--pile {v}: the built-in piles are builtin:f0, builtin:f6 and \
                                 builtin:f25"
                            ))
                        })?,
                    None => bench::read_pile(std::path::Path::new(v)).map_err(Failure::Input)?,
                };
                initial = Some((v.to_string(), grains));
            }
            "--set" => {
                set = match args.value(a)? {
                    "a" | "A" => 'a',
                    "b" | "B" => 'b',
                    "c" | "C" => 'c',
                    s => {
                        return Err(Failure::Usage(format!(
                            "--set must be a, b or c, got `{s}`"
                        )))
                    }
                }
            }
            "--insertions" => insertions = Some(args.number(a)?),
            "--interval" => interval = Some(args.number(a)?),
            "--seed" => seed = Some(args.number(a)?),
            "--out" => out = Some(PathBuf::from(args.value(a)?)),
            "--sample-interval" => sample_interval = args.number(a)?,
            "--extra-steps" => extra_steps = args.number(a)?,
            "--param" => {
                let p = args.value(a)?;
                let (k, v) = p.split_once('=').ok_or_else(|| {
                    Failure::Usage(format!("--param wants NAME=VALUE, got `{p}`"))
                })?;
                params.push((k.trim().to_string(), v.trim().to_string()));
            }
            "--list-params" => {
                // NAME = DEFAULT, then the unit and meaning as a comment.
                for (k, v) in Config::default().parameters() {
                    let setting = format!("{k} = {v}");
                    let help = Config::parameter_help(k).unwrap_or_default();
                    println!("{setting:<40} # {help}");
                }
                return Ok(None);
            }
            "--quiet" => quiet = true,
            "--snapshot-every" => snapshot_every = args.number(a)?,
            "--checkpoint-every" => checkpoint_every = args.number(a)?,
            "--help" | "-h" => {
                print!("{USAGE}");
                return Ok(None);
            }
            other => return Err(Failure::Usage(format!("unknown option `{other}`"))),
        }
    }
    let paper_set = match set {
        'a' => PaperSet::A,
        'b' => PaperSet::B,
        _ => PaperSet::C,
    };
    let mut cfg = Config::paper(paper_set, f);
    if let Some(n) = insertions {
        cfg.insertion_count = n;
    }
    if let Some(n) = interval {
        cfg.insertion_interval = n;
    }
    if let Some(s) = seed {
        cfg.seed = s;
    }
    for (k, v) in &params {
        set_param(&mut cfg, k, v)?;
    }
    cfg.validate().map_err(|e| Failure::Usage(e.to_string()))?;
    Ok(Some(RunOptions {
        cfg,
        set,
        out,
        sample_interval,
        extra_steps,
        quiet,
        checkpoint_every,
        snapshot_every,
        skip_finished: false,
        shared_process: false,
        initial,
    }))
}

/// A command's arguments, walked in order: a flag that takes a value takes the argument after
/// it, whatever that looks like (so `--f -1` gives -1 to `--f`).
struct ArgWalk<'a> {
    rest: std::slice::Iter<'a, String>,
}

impl<'a> ArgWalk<'a> {
    fn new(args: &'a [String]) -> Self {
        ArgWalk { rest: args.iter() }
    }

    /// The next argument: a flag, or a positional one.
    fn next_arg(&mut self) -> Option<&'a str> {
        self.rest.next().map(String::as_str)
    }

    /// The value after `flag`, or a usage error naming the flag.
    fn value(&mut self, flag: &str) -> Result<&'a str, Failure> {
        self.next_arg()
            .ok_or_else(|| Failure::Usage(format!("{flag} needs a value")))
    }

    /// The value after `flag`, parsed as a number (see [`parse_num`]).
    fn number<T: std::str::FromStr>(&mut self, flag: &str) -> Result<T, Failure> {
        parse_num(flag, self.value(flag)?)
    }
}

fn parse_num<T: std::str::FromStr>(name: &str, s: &str) -> Result<T, Failure> {
    s.parse()
        .map_err(|_| Failure::Usage(format!("{name}: `{s}` is not a valid number")))
}

/// Sets one parameter by name (`--param NAME=VALUE`).
fn set_param(c: &mut Config, name: &str, v: &str) -> Result<(), Failure> {
    c.set_parameter(name, v).map_err(|e| {
        let hint = if e.message().starts_with("unknown parameter") {
            " (see `magpile run --list-params`)"
        } else {
            ""
        };
        Failure::Usage(format!("{}{hint}", e.message()))
    })
}

/// Resets the process's peak resident memory to its current size (Linux ≥ 4.0:
/// `/proc/self/clear_refs`), so that the next [`peak_rss_mib`] measures what follows.
fn reset_peak_rss() -> bool {
    std::fs::write("/proc/self/clear_refs", "5").is_ok()
}

fn quick_default() -> Result<(), Failure> {
    println!(
        "magpile {}: quick default run — the paper's set (a) at f = 0, one grain every 3000 \
         steps of 5 µs,",
        env!("CARGO_PKG_VERSION")
    );
    println!(
        "800 insertions onto the built-in steady pile of 659 grains (benches/data/pile_f0.txt): \
         about a minute;\nresults in ./magpile-quick. Magnetized: `magpile run --f 6 --pile \
         builtin:f6 --insertions 2000 --out DIR`;\nthe paper's runs: 12000 insertions from an \
         empty box (`magpile help`).\n"
    );
    // The folder is the quick run's own: a previous quick run's outputs are replaced, any
    // other file makes it refuse (it never deletes what it did not write).
    let dir = std::path::Path::new("magpile-quick");
    if dir.exists() {
        const OWN: [&str; 10] = [
            "summary.json",
            "config.txt",
            "counts.csv",
            "surface.csv",
            "outflow.csv",
            "avalanches.csv",
            "final.txt",
            "pile.svg",
            "checkpoint.bin",
            "progress.txt",
        ];
        let entries = std::fs::read_dir(dir)
            .map_err(|e| Failure::Run(format!("cannot read {}: {e}", dir.display())))?;
        let mut own = Vec::new();
        for e in entries {
            let e = e.map_err(|e| Failure::Run(format!("cannot read {}: {e}", dir.display())))?;
            let name = e.file_name();
            if !OWN.iter().any(|o| name == *o) {
                return Err(Failure::Usage(format!(
                    "{} holds {}, which a quick run does not write: move it away first",
                    dir.display(),
                    name.to_string_lossy()
                )));
            }
            own.push(e.path());
        }
        for p in own {
            std::fs::remove_file(&p)
                .map_err(|e| Failure::Run(format!("cannot remove {}: {e}", p.display())))?;
        }
    }
    let args: Vec<String> = [
        "--f",
        "0",
        "--set",
        "a",
        "--insertions",
        "800",
        "--pile",
        "builtin:f0",
        "--out",
        "magpile-quick",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    run(&args)
}

fn run(args: &[String]) -> Result<(), Failure> {
    let Some(opts) = parse_run(args)? else {
        return Ok(());
    };
    execute(&opts, true)
}

/// Runs one simulation; `print`: the human-readable summary on stdout.
fn execute(opts: &RunOptions, print: bool) -> Result<(), Failure> {
    let cfg = opts.cfg.clone();
    let total_steps = cfg.insertion_count * cfg.insertion_interval + opts.extra_steps;
    // This run's own peak memory, unless other runs share the process right now (a sweep
    // with several jobs; a sweep with one job runs one after the other).
    let peak_is_this_runs = !opts.shared_process && reset_peak_rss();
    let observer_options = ObserverOptions {
        sample_interval: opts.sample_interval,
        ..ObserverOptions::default()
    };
    if let Some(dir) = &opts.out {
        // A finished run is never started over: its files would mix with the new run's, and
        // a run killed midway would leave a folder that `magpile status` calls done.
        if !opts.skip_finished && dir.join("summary.json").exists() {
            return Err(Failure::Input(format!(
                "{} holds a finished run (summary.json): choose another --out or delete the \
                 folder",
                dir.display()
            )));
        }
        std::fs::create_dir_all(dir)
            .map_err(|e| Failure::Run(format!("cannot create {}: {e}", dir.display())))?;
    }
    // One process per run directory: held until this function returns.
    let _lock = opts.out.as_deref().map(RunLock::take).transpose()?;
    if let Some(dir) = opts.out.as_ref().filter(|_| opts.skip_finished) {
        if dir.join("summary.json").exists() {
            return Err(Failure::Busy(format!(
                "{} was finished meanwhile by another process",
                dir.display()
            )));
        }
    }
    // The configuration is in the folder while the run goes (`magpile status` reads it).
    if let Some(dir) = &opts.out {
        write_file(dir.join("config.txt"), &config_text(&cfg, opts))?;
    }
    let checkpoint_path = opts
        .out
        .as_ref()
        .filter(|_| opts.checkpoint_every > 0)
        .map(|d| d.join("checkpoint.bin"));
    let resumed = match (&checkpoint_path, &opts.out) {
        (Some(p), Some(dir)) if p.exists() => {
            Some(load_run_checkpoint(p, dir, &cfg, observer_options)?)
        }
        _ => None,
    };
    let (mut world, mut observer, mut series, mut particle_steps, wall_before) = match resumed {
        Some(r) => {
            if print || !opts.quiet {
                eprintln!(
                    "resuming from {} at step {}",
                    checkpoint_path.as_ref().unwrap().display(),
                    r.world.step_count()
                );
            }
            if let Some(dir) = &opts.out {
                trim_dump(&dir.join("snapshots.dump"), r.world.step_count())?;
            }
            (
                r.world,
                r.observer,
                Some(r.series),
                r.particle_steps,
                r.wall_seconds,
            )
        }
        None => (
            match &opts.initial {
                Some((_, grains)) => World::from_snapshot(cfg.clone(), grains)?,
                None => World::new(cfg.clone())?,
            },
            PileObserver::new(observer_options, cfg.time_step, opts.out.is_some())?,
            opts.out
                .as_deref()
                .map(RunSeries::create)
                .transpose()
                .map_err(Failure::Run)?,
            0.0,
            0.0,
        ),
    };
    let mut next_checkpoint =
        (world.step_count() / opts.checkpoint_every.max(1) + 1) * opts.checkpoint_every.max(1);
    let started = Instant::now();
    let mut rate_meter = RateMeter::new(0.0, world.step_count());
    let terminal = std::io::stderr().is_terminal();
    let chunk = (cfg.insertion_interval * 50).max(opts.sample_interval);
    let mut last_line = Instant::now();
    let mut last_progress_file = Instant::now();
    while world.step_count() < total_steps {
        let mut n = chunk.min(total_steps - world.step_count());
        if checkpoint_path.is_some() {
            n = n.min(next_checkpoint - world.step_count());
        }
        if let (Some(_), Some(q)) = (
            &opts.out,
            world.step_count().checked_div(opts.snapshot_every),
        ) {
            n = n.min((q + 1) * opts.snapshot_every - world.step_count());
        }
        let before = world.particle_count() as f64;
        observer.advance(&mut world, n)?;
        // The observer keeps what it needs; free the world's queue.
        world.take_outflow(usize::MAX);
        // The series go to disk as the run goes, so memory does not grow with the run.
        if let Some(s) = &mut series {
            let (counts, surface) = observer.analysis_mut().take_series();
            s.append(&counts, &surface, &observer.take_outflow_events())
                .map_err(Failure::Run)?;
        }
        particle_steps += n as f64 * 0.5 * (before + world.particle_count() as f64);
        rate_meter.record(started.elapsed().as_secs_f64(), world.step_count());
        if !opts.quiet
            && (terminal
                || last_line.elapsed().as_secs_f64() > 5.0
                || world.step_count() == total_steps)
        {
            last_line = Instant::now();
            progress(&world, &observer, total_steps, rate_meter.rate(), terminal);
        }
        if let Some(dir) = &opts.out {
            if last_progress_file.elapsed().as_secs_f64() >= PROGRESS_FILE_SECONDS {
                last_progress_file = Instant::now();
                write_progress_file(dir, world.step_count(), total_steps, &rate_meter)?;
            }
            if opts.snapshot_every > 0 && world.step_count() % opts.snapshot_every == 0 {
                append_dump(&dir.join("snapshots.dump"), &world)?;
            }
        }
        if let (Some(p), Some(s)) = (&checkpoint_path, &mut series) {
            if world.step_count() == next_checkpoint && world.step_count() < total_steps {
                let wall = wall_before + started.elapsed().as_secs_f64();
                save_run_checkpoint(p, &world, s, particle_steps, wall)?;
                next_checkpoint += opts.checkpoint_every;
            }
        }
    }
    if terminal && !opts.quiet {
        eprintln!();
    }
    let wall = wall_before + started.elapsed().as_secs_f64();
    observer.analysis_mut().finish();
    let measured = SeriesResults::of(&mut observer, series.as_mut())?;
    let summary = Summary::new(
        opts,
        &world,
        &observer,
        &measured,
        wall,
        particle_steps,
        peak_is_this_runs,
    );
    if print {
        summary.print();
    }
    if let Some(dir) = &opts.out {
        write_outputs(dir, opts, &world, &observer, &summary)?;
        if let Some(p) = &checkpoint_path {
            // The run is complete: its results are written, the checkpoint is not needed.
            let _ = std::fs::remove_file(p);
        }
        if print {
            println!("results in {}", dir.display());
        }
    }
    Ok(())
}

/// `DIR/lock`: the id of the process that runs in DIR and the id of the machine's boot, so
/// that two processes (two sweeps over one directory, or a `run` started twice) never write the
/// same run. Removed when the run ends, however it ends, short of the process being killed; a
/// lock left by a process that no longer exists (checked in /proc) or written before the
/// machine last booted (a process id may be reused since) is taken over.
struct RunLock(PathBuf);

/// This boot's id (`/proc/sys/kernel/random/boot_id`), if the system has one.
fn boot_id() -> Option<String> {
    std::fs::read_to_string("/proc/sys/kernel/random/boot_id")
        .ok()
        .map(|t| t.trim().to_string())
        .filter(|t| !t.is_empty())
}

/// The process id a lock's text (`PID` or `PID BOOT_ID`) names, if it is readable.
fn lock_holder(text: &str) -> Option<u32> {
    text.split_whitespace().next()?.parse().ok()
}

/// Whether the process named by a lock's text (`PID` or `PID BOOT_ID`) may still hold it:
/// false when its boot is not this one or (with /proc) the process is gone; true when it
/// cannot be told (no /proc, unreadable text).
fn lock_holder_alive(text: &str) -> bool {
    let Some(pid) = lock_holder(text) else {
        return true;
    };
    if let (Some(theirs), Some(ours)) = (text.split_whitespace().nth(1), boot_id()) {
        if theirs != ours {
            return false;
        }
    }
    if !std::path::Path::new("/proc/self").exists() {
        return true;
    }
    std::path::Path::new(&format!("/proc/{pid}")).exists()
}

impl RunLock {
    fn take(dir: &std::path::Path) -> Result<RunLock, Failure> {
        let path = dir.join("lock");
        let me = std::process::id();
        for _ in 0..2 {
            match std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&path)
            {
                Ok(mut f) => {
                    let boot = boot_id().unwrap_or_default();
                    writeln!(f, "{me} {boot}").map_err(|e| {
                        Failure::Run(format!("cannot write {}: {e}", path.display()))
                    })?;
                    return Ok(RunLock(path));
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                    let text = std::fs::read_to_string(&path).unwrap_or_default();
                    let holder = lock_holder(&text);
                    let alive = lock_holder_alive(&text);
                    if alive {
                        return Err(Failure::Busy(format!(
                            "{} is in use by process {} ({}); if no magpile is running there, \
                             delete the lock",
                            dir.display(),
                            holder.map_or("?".to_string(), |p| p.to_string()),
                            path.display()
                        )));
                    }
                    // Stale: its process is gone.
                    let _ = std::fs::remove_file(&path);
                }
                Err(e) => {
                    return Err(Failure::Run(format!(
                        "cannot create {}: {e}",
                        path.display()
                    )))
                }
            }
        }
        Err(Failure::Busy(format!(
            "{} is being taken by another process at the same moment",
            path.display()
        )))
    }
}

impl Drop for RunLock {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}

/// Appends the current state to a LAMMPS-style text dump (z = 0; box = the bottom and the
/// cutoff region; `frozen` 1 for grains stuck on the bottom).
fn append_dump(path: &std::path::Path, world: &World) -> Result<(), Failure> {
    use std::io::Write as _;
    let step = world.step_count();
    let snap = Snapshot::of(world);
    let (vx, vy) = world.velocities();
    let omega = world.angular_velocities();
    let cut = world.config().magnetic_cutoff();
    let top = snap
        .disks
        .iter()
        .map(|d| d.y + d.radius)
        .fold(0.0, f64::max);
    let mut s = format!(
        "ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ATOMS\n{}\nITEM: BOX BOUNDS ff ff pp\n0 {:e}\n{:e} {:e}\n-0.0005 0.0005\nITEM: ATOMS id type x y z radius vx vy omega frozen\n",
        snap.disks.len(),
        world.bottom_length() + cut,
        -cut,
        top.max(cut)
    );
    for (i, d) in snap.disks.iter().enumerate() {
        let _ = writeln!(
            s,
            "{} 1 {:e} {:e} 0 {:e} {:e} {:e} {:e} {}",
            snap.ids[i], d.x, d.y, d.radius, vx[i], vy[i], omega[i], snap.frozen[i] as u8
        );
    }
    std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(path)
        .and_then(|mut f| f.write_all(s.as_bytes()))
        .map_err(|e| Failure::Run(format!("cannot write {}: {e}", path.display())))
}

/// On resume: drops the snapshots written after the checkpoint's step (they are written again).
fn trim_dump(path: &std::path::Path, step: u64) -> Result<(), Failure> {
    let Ok(text) = std::fs::read_to_string(path) else {
        return Ok(());
    };
    let mut keep = text.len();
    let mut at = 0;
    while let Some(i) = text[at..].find("ITEM: TIMESTEP\n") {
        let start = at + i;
        let rest = &text[start + 15..];
        let s: u64 = rest
            .lines()
            .next()
            .and_then(|l| l.trim().parse().ok())
            .unwrap_or(0);
        if s > step {
            keep = start;
            break;
        }
        at = start + 15;
    }
    if keep < text.len() {
        std::fs::write(path, &text[..keep])
            .map_err(|e| Failure::Run(format!("cannot write {}: {e}", path.display())))?;
    }
    Ok(())
}

/// First word of a run checkpoint's payload since the series are kept on disk (the earlier
/// layout, which held the series inside the checkpoint, starts with the world's length).
const RUN_CHECKPOINT_TAG: u64 = u64::from_le_bytes(*b"RUNSER01");

/// A run checkpoint: the tag, the world's checkpoint, how far each series file was written
/// (length and hash; the files are put on disk first), and the cost so far.
fn save_run_checkpoint(
    path: &std::path::Path,
    world: &World,
    series: &mut RunSeries,
    particle_steps: f64,
    wall: f64,
) -> Result<(), Failure> {
    use magpile::checkpoint::{seal, write_atomically, Writer};
    let marks = series.marks().map_err(Failure::Run)?;
    let mut w = Writer::default();
    w.u64(RUN_CHECKPOINT_TAG);
    let world_bytes = world.checkpoint()?;
    w.u64(world_bytes.len() as u64);
    w.buf.extend_from_slice(&world_bytes);
    for m in marks {
        m.save(&mut w);
    }
    w.f64(particle_steps);
    w.f64(wall);
    write_atomically(path, &seal(&w.buf))
        .map_err(|e| Failure::Run(format!("cannot write {}: {e}", path.display())))
}

/// A run resumed from its checkpoint.
struct Resumed {
    world: World,
    observer: PileObserver,
    series: RunSeries,
    particle_steps: f64,
    wall_seconds: f64,
}

/// The world stored in the payload of a run checkpoint (what `checkpoint::open` returns), and
/// what follows it (the series marks and the run's cost so far).
fn checkpoint_world(payload: &[u8]) -> Result<(World, &[u8]), String> {
    let mut r = magpile::checkpoint::Reader::new(payload);
    let m = |e: magpile::Error| e.to_string();
    if r.u64("run checkpoint").map_err(m)? != RUN_CHECKPOINT_TAG {
        return Err(
            "the checkpoint was written by an earlier magpile, which kept the time \
                    series inside it; resume it with that build"
                .into(),
        );
    }
    let len = r.u64("world").map_err(m)? as usize;
    if len > payload.len() - 16 {
        return Err("checkpoint is corrupt: world length".into());
    }
    let world = World::from_checkpoint(&payload[16..16 + len]).map_err(m)?;
    Ok((world, &payload[16 + len..]))
}

/// The world of the run checkpoint file `path`, for reading its state (`magpile flow`).
fn read_checkpoint_world(path: &std::path::Path) -> Result<World, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let payload =
        magpile::checkpoint::open(&bytes).map_err(|e| format!("{}: {e}", path.display()))?;
    checkpoint_world(payload)
        .map(|(world, _)| world)
        .map_err(|e| format!("{}: {e}", path.display()))
}

/// Loads a run checkpoint and the series files it refers to, and rebuilds the observer by
/// replaying the series. Nothing is changed on disk unless everything checks out.
fn load_run_checkpoint(
    path: &std::path::Path,
    dir: &std::path::Path,
    cfg: &Config,
    options: ObserverOptions,
) -> Result<Resumed, Failure> {
    use magpile::checkpoint::{open, Reader};
    let fail = |m: String| {
        Failure::Input(format!(
            "{}: {m}; delete it to start the run afresh",
            path.display()
        ))
    };
    let bytes = std::fs::read(path).map_err(|e| fail(format!("cannot read: {e}")))?;
    let payload = open(&bytes).map_err(|e| fail(e.to_string()))?;
    let m = |e: magpile::Error| fail(e.to_string());
    let (world, rest) = checkpoint_world(payload).map_err(fail)?;
    if format!("{:?}", world.config()) != format!("{cfg:?}") {
        return Err(fail(
            "the checkpoint belongs to a run with a different configuration".into(),
        ));
    }
    let mut r = Reader::new(rest);
    let marks = [
        Mark::load(&mut r).map_err(m)?,
        Mark::load(&mut r).map_err(m)?,
        Mark::load(&mut r).map_err(m)?,
    ];
    let particle_steps = r.f64("cost").map_err(m)?;
    let wall = r.f64("cost").map_err(m)?;
    if !r.finished() {
        return Err(fail("checkpoint is corrupt: trailing data".into()));
    }
    let (series, data) = RunSeries::resume(dir, marks)
        .map_err(|e| fail(format!("cannot resume its time series: {e}")))?;
    // The records stay on disk; the observer keeps only what comes after the checkpoint.
    let observer = PileObserver::replay(
        options,
        world.config().time_step,
        &data.counts,
        &data.surface,
        &data.outflow,
        world.outflow_total(),
        false,
    )
    .map_err(m)?;
    drop(data);
    Ok(Resumed {
        world,
        observer,
        series,
        particle_steps,
        wall_seconds: wall,
    })
}

// ---------------------------------------------------------------------------------------
// report

/// `magpile status DIR...`: one line per run directory under each DIR (or DIR itself when it
/// is a run: it has a `config.txt`, `counts.csv`, checkpoint or lock), in name order.
fn status_command(args: &[String]) -> Result<(), Failure> {
    if args.is_empty() {
        return Err(Failure::Usage("status needs a run or sweep folder".into()));
    }
    if let Some(flag) = args.iter().find(|a| a.starts_with("--")) {
        return Err(Failure::Usage(format!("unexpected argument `{flag}`")));
    }
    for dir in args.iter().map(PathBuf::from) {
        let is_run = |p: &std::path::Path| {
            ["config.txt", "counts.csv", "checkpoint.bin", "lock"]
                .iter()
                .any(|f| p.join(f).exists())
        };
        let mut runs: Vec<PathBuf> = if is_run(&dir) {
            vec![dir.clone()]
        } else {
            std::fs::read_dir(&dir)
                .map_err(|e| Failure::Input(format!("cannot read {}: {e}", dir.display())))?
                .flatten()
                .map(|e| e.path())
                .filter(|p| is_run(p))
                .collect()
        };
        runs.sort();
        if runs.is_empty() {
            println!("{}: no run folder under it", dir.display());
        }
        for run in runs {
            println!("{}: {}", run.display(), run_state(&run));
        }
    }
    Ok(())
}

/// What state the run in `dir` is in, in words (see `magpile status`).
fn run_state(dir: &std::path::Path) -> String {
    // Steps of the whole run by its configuration (insertions × interval; a run with
    // --extra-steps goes on after that) and the last step its count series reached.
    let total = std::fs::read_to_string(dir.join("config.txt"))
        .ok()
        .and_then(|t| Config::from_parameter_text(&t).ok())
        .map(|c| c.insertion_count * c.insertion_interval);
    let reached = std::fs::read_to_string(dir.join("counts.csv"))
        .ok()
        .and_then(|t| t.lines().last()?.split(',').next()?.parse::<u64>().ok());
    let progress_at = |reached: Option<u64>| match (reached, total) {
        (Some(r), Some(t)) if t > 0 => {
            format!("step {r} of {t} ({:.0} %)", 100.0 * r as f64 / t as f64)
        }
        (Some(r), _) => format!("step {r}"),
        _ => "no steps recorded".into(),
    };
    let progress = progress_at(reached);
    if dir.join("summary.json").exists() {
        let wall = std::fs::read_to_string(dir.join("summary.json"))
            .ok()
            .and_then(|t| {
                report::parse_flat_json(&t)
                    .get("wall_seconds")?
                    .parse::<f64>()
                    .ok()
            });
        return match wall {
            Some(w) => format!("done ({progress}, {w:.0} s)"),
            None => format!("done ({progress})"),
        };
    }
    let checkpoint = dir.join("checkpoint.bin").exists();
    let lock = std::fs::read_to_string(dir.join("lock")).ok();
    let holder = lock
        .as_deref()
        .and_then(lock_holder)
        .map_or("?".to_string(), |p| p.to_string());
    match (lock, checkpoint) {
        (Some(text), _) if lock_holder_alive(&text) => match time_left(dir) {
            // The progress file is rewritten more often than the count series is flushed.
            Some((step, left)) => format!(
                "running, process {holder} ({}), {left}",
                progress_at(reached.max(Some(step)))
            ),
            None => format!("running, process {holder} ({progress})"),
        },
        (Some(_), true) => format!(
            "stopped at {progress}, stale lock of process {holder} (taken over by the next \
             run); resumes from its last checkpoint"
        ),
        (Some(_), false) => {
            format!("stopped at {progress}, stale lock of process {holder}, no checkpoint")
        }
        (None, true) => format!("stopped at {progress}; resumes from its last checkpoint"),
        (None, false) => format!("not complete ({progress}), no checkpoint: starts again"),
    }
}

/// `magpile flow [--from STEP] [--to STEP] [--parts N] [--corner-width W] [--json] RUN_DIR...`.
fn flow_command(args: &[String]) -> Result<(), Failure> {
    let mut opts = flow::FlowOptions {
        from_step: None,
        to_step: None,
        parts: 3,
        corner_width_d: 3.0,
    };
    let mut dirs = Vec::new();
    let mut json = false;
    let mut args = ArgWalk::new(args);
    while let Some(a) = args.next_arg() {
        match a {
            "--json" => json = true,
            "--from" => opts.from_step = Some(args.number(a)?),
            "--to" => opts.to_step = Some(args.number(a)?),
            "--parts" => opts.parts = args.number(a)?,
            "--corner-width" => opts.corner_width_d = args.number(a)?,
            d if !d.starts_with("--") => dirs.push(PathBuf::from(d)),
            other => return Err(Failure::Usage(format!("unexpected argument `{other}`"))),
        }
    }
    if dirs.is_empty() {
        return Err(Failure::Usage(
            "flow needs a run folder (or several)".into(),
        ));
    }
    if opts.parts == 0 {
        return Err(Failure::Usage("--parts must be at least 1".into()));
    }
    if !(opts.corner_width_d.is_finite() && opts.corner_width_d >= 0.0) {
        return Err(Failure::Usage(
            "--corner-width must be a finite number >= 0 (mean diameters)".into(),
        ));
    }
    if let (Some(from), Some(to)) = (opts.from_step, opts.to_step) {
        if to <= from {
            return Err(Failure::Usage(format!(
                "--to ({to}) must be above --from ({from})"
            )));
        }
    }
    // Every folder is read before anything is printed: a bad one stops the command with its
    // reason instead of leaving half a listing.
    let texts = dirs
        .iter()
        .map(|d| {
            if json {
                flow::flow_json(d, &opts)
            } else {
                flow::flow_text(d, &opts)
            }
        })
        .collect::<Result<Vec<_>, _>>()
        .map_err(Failure::Input)?;
    if json {
        // One array, an object per run folder, in the order given.
        println!("[\n{}\n]", texts.join(",\n"));
    } else {
        for t in texts {
            print!("{t}");
        }
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------
// bench

const BENCH_USAGE: &str = "\
magpile bench — speed benchmark on a steady pile (issues #6, #36)

USAGE
  magpile bench [--f F] [--pile FILE] [--steps N] [--repeats R] [--refresh K]
                [--dipole-update exact|bounded] [--bound METRES] [--param NAME=VALUE]... [--json]

Loads a pile into the paper's set (a) at f (removal rule BeyondCutoff, insertion every 3000
steps, as the pile was grown), runs it for N steps and prints the cost of a step: ns per
particle-step (wall time and the thread's CPU time of World::step over the sum of the grains
over the steps, best of R repeats), dipole pairs per grain within the magnetic cutoff (counted
every 1000 steps, outside the timing), the peak resident memory (VmHWM), the instruction set
of the dipole pass and the CPU. The same measurement as `cargo run --release --example bench`.

OPTIONS
  --f F               force ratio; without --pile, picks the committed pile          [6]
                      benches/data/pile_f<F>.txt (F = 0, 6 or 25; built into the program)
  --pile FILE         another pile: `#` lines, then `x y vx vy omega diameter frozen` (SI)
  --steps N           steps per repeat (>= 1)                                          [20000]
  --repeats R         repeats, the fastest is reported (>= 1)                          [3]
  --refresh K         magnetic_refresh_interval: dipole forces every K steps           [1]
                      (K > 1: the multiple-time-step mode, which sets dipole_update = exact)
  --dipole-update U   the parameter dipole_update (exact | bounded)
  --bound METRES      the parameter dipole_displacement_bound (m)
  --param NAME=VALUE  any parameter of magpile::Config (`magpile run --list-params`);
                      the settings apply in the order given, after the pile's configuration
  --json              one JSON object: f, steps, grains, ns_per_particle_step,
                      ns_per_particle_step_cpu, dipole_pairs_per_grain, dipole_update,
                      dipole_displacement_bound, refresh, repeats, instruction_set,
                      cpu_model, peak_rss_mib, magpile_version, ...

ENVIRONMENT
  MAGPILE_SIMD=scalar|avx2  time a narrower dipole pass than the CPU's widest

Exit codes: 0 success, 1 simulation error, 2 bad usage or malformed pile.
";

fn bench_command(args: &[String]) -> Result<(), Failure> {
    let mut f: f64 = 6.0;
    let mut pile: Option<PathBuf> = None;
    let mut steps: u64 = 20_000;
    let mut repeats: usize = 3;
    let mut json = false;
    // Parameter settings, in the order given.
    let mut settings: Vec<(String, String)> = Vec::new();
    let mut args = ArgWalk::new(args);
    while let Some(a) = args.next_arg() {
        match a {
            "--f" => f = args.number(a)?,
            "--pile" => pile = Some(PathBuf::from(args.value(a)?)),
            "--steps" => steps = args.number(a)?,
            "--repeats" => repeats = args.number(a)?,
            "--refresh" => {
                let k: u64 = args.number(a)?;
                // Multiple time steps hold the exact forces: they imply the exact update.
                if k > 1 {
                    settings.push(("dipole_update".into(), "exact".into()));
                }
                settings.push(("magnetic_refresh_interval".into(), k.to_string()));
            }
            "--dipole-update" => {
                settings.push(("dipole_update".into(), args.value(a)?.to_string()));
            }
            "--bound" => {
                let v = args.value(a)?;
                parse_num::<f64>(a, v)?;
                settings.push(("dipole_displacement_bound".into(), v.to_string()));
            }
            "--param" => {
                let p = args.value(a)?;
                let (k, v) = p.split_once('=').ok_or_else(|| {
                    Failure::Usage(format!("--param wants NAME=VALUE, got `{p}`"))
                })?;
                settings.push((k.trim().to_string(), v.trim().to_string()));
            }
            "--json" => json = true,
            other => return Err(Failure::Usage(format!("unknown bench option `{other}`"))),
        }
    }
    if !(f.is_finite() && f >= 0.0) {
        return Err(Failure::Usage(format!(
            "--f must be a finite number >= 0, got {f}"
        )));
    }
    if steps == 0 {
        return Err(Failure::Usage("--steps must be at least 1".into()));
    }
    if repeats == 0 {
        return Err(Failure::Usage("--repeats must be at least 1".into()));
    }
    let (grains, pile_name) = match &pile {
        Some(p) => (
            bench::read_pile(p).map_err(Failure::Input)?,
            p.display().to_string(),
        ),
        None => (
            bench::committed_pile(f)
                .map_err(|e| Failure::Usage(format!("{e}; pass a pile with --pile FILE")))?,
            bench::committed_pile_name(f),
        ),
    };
    let mut cfg = bench::pile_config(f);
    for (k, v) in &settings {
        set_param(&mut cfg, k, v)?;
    }
    cfg.validate().map_err(|e| Failure::Usage(e.to_string()))?;
    // A pile the engine refuses (a non-finite value, a non-positive diameter) is bad input;
    // a failure while stepping is a simulation error.
    World::from_snapshot(cfg.clone(), &grains)
        .map_err(|e| Failure::Input(format!("{pile_name}: {e}")))?;
    let t = bench::best_of(&cfg, &grains, steps, repeats)?;
    let (update, bound) = bench::dipole_update(&cfg);
    let peak = peak_rss_mib();
    let cpu = bench::cpu_model();
    let magnetic = cfg.force_ratio > 0.0;
    if json {
        let fields: Vec<(&str, Json)> = vec![
            (
                "magpile_version",
                Json::Str(env!("CARGO_PKG_VERSION").into()),
            ),
            ("f", Json::Num(cfg.force_ratio)),
            ("pile", Json::Str(pile_name)),
            ("grains", Json::Int(t.grains as u64)),
            ("grains_end", Json::Int(t.grains_end as u64)),
            ("steps", Json::Int(steps)),
            ("repeats", Json::Int(repeats as u64)),
            ("refresh", Json::Int(cfg.magnetic_refresh_interval)),
            ("dipole_update", Json::Str(update)),
            (
                "dipole_displacement_bound",
                bound.map_or(Json::Null, Json::Num),
            ),
            ("ns_per_particle_step", Json::Num(t.ns_per_particle_step())),
            (
                "ns_per_particle_step_cpu",
                Json::Num(t.cpu_ns_per_particle_step()),
            ),
            ("particle_steps", Json::Int(t.particle_steps)),
            ("wall_seconds", Json::Num(t.wall_seconds)),
            ("cpu_seconds", Json::Num(t.cpu_seconds)),
            (
                "dipole_pairs_per_grain",
                Json::Num(t.dipole_pairs_per_grain()),
            ),
            ("dipole_pairs", Json::Num(t.dipole_pairs())),
            (
                "dipole_pairs_per_second",
                Json::Num(t.dipole_pairs_per_second()),
            ),
            (
                "magnetic_cutoff_d",
                Json::Num(cfg.magnetic_cutoff_diameters),
            ),
            ("contact_list_rebuilds", Json::Int(t.lists[0])),
            ("dipole_list_rebuilds", Json::Int(t.lists[1])),
            ("peak_rss_mib", peak.map_or(Json::Null, Json::Num)),
            (
                "instruction_set",
                Json::Str(magpile::instruction_set().into()),
            ),
            ("cpu_model", Json::Str(cpu)),
        ];
        let body: Vec<String> = fields
            .iter()
            .map(|(k, v)| format!("  {}: {}", json_string(k), v.render()))
            .collect();
        println!("{{\n{}\n}}", body.join(",\n"));
        return Ok(());
    }
    let dipoles = if !magnetic {
        "no dipoles (f = 0)".to_string()
    } else {
        let every = match cfg.magnetic_refresh_interval {
            1 => "every step".to_string(),
            k => format!("every {k} steps"),
        };
        let bound = match bound {
            Some(b) if update != "exact" => format!(", bound {b} m"),
            _ => String::new(),
        };
        format!("dipoles {every}, {update} update{bound}")
    };
    println!(
        "magpile {} bench: f = {}, {pile_name} ({} grains), {steps} steps, best of {repeats}, {dipoles}",
        env!("CARGO_PKG_VERSION"),
        cfg.force_ratio,
        t.grains,
    );
    println!(
        "  ns / particle-step   {:.1} wall, {:.1} CPU",
        t.ns_per_particle_step(),
        t.cpu_ns_per_particle_step()
    );
    if magnetic {
        println!(
            "  dipole pairs/grain   {:.1} (within {} D̄)",
            t.dipole_pairs_per_grain(),
            cfg.magnetic_cutoff_diameters
        );
    }
    println!(
        "  peak RSS             {}",
        peak.map_or("unknown".into(), |m| format!("{m:.1} MiB"))
    );
    println!(
        "  machine              dipole pass {}, {cpu}",
        magpile::instruction_set()
    );
    Ok(())
}

fn report_command(args: &[String]) -> Result<(), Failure> {
    let mut out = None;
    let mut dirs = Vec::new();
    let mut args = ArgWalk::new(args);
    while let Some(a) = args.next_arg() {
        match a {
            "--out" => out = Some(PathBuf::from(args.value(a)?)),
            d if !d.starts_with("--") => dirs.push(PathBuf::from(d)),
            other => return Err(Failure::Usage(format!("unexpected argument `{other}`"))),
        }
    }
    if dirs.is_empty() {
        return Err(Failure::Usage(
            "report needs the sweep folder (or several)".into(),
        ));
    }
    // One folder: the report goes into it by default. Several: say where.
    let out = match (out, dirs.as_slice()) {
        (Some(out), _) => out,
        (None, [dir]) => dir.join("report"),
        (None, _) => {
            return Err(Failure::Usage(
                "a report of several sweep folders needs --out DIR".into(),
            ))
        }
    };
    let listed: Vec<String> = dirs.iter().map(|d| d.display().to_string()).collect();
    let command = format!(
        "magpile report {} --out {}",
        listed.join(" "),
        out.display()
    );
    report::report(&dirs, &out, &command).map_err(Failure::Input)?;
    println!("report in {}", out.join("report.md").display());
    Ok(())
}

// ---------------------------------------------------------------------------------------
// sweep

fn sweep(args: &[String]) -> Result<(), Failure> {
    let mut fs = vec!["0".to_string()];
    let mut sets = vec!["a".to_string()];
    let mut seeds = vec!["1".to_string()];
    let mut passthrough: Vec<String> = Vec::new();
    let mut out = None;
    let mut jobs = std::thread::available_parallelism().map_or(1, |n| n.get());
    let mut args = ArgWalk::new(args);
    let list = |v: &str| {
        v.split(',')
            .map(|s| s.trim().to_string())
            .filter(|s| !s.is_empty())
            .collect::<Vec<_>>()
    };
    while let Some(a) = args.next_arg() {
        match a {
            "--f" => fs = list(args.value(a)?),
            "--sets" | "--set" => sets = list(args.value(a)?),
            "--seeds" | "--seed" => seeds = list(args.value(a)?),
            "--out" => out = Some(PathBuf::from(args.value(a)?)),
            "--jobs" => jobs = args.number(a)?,
            "--insertions" | "--interval" | "--sample-interval" | "--extra-steps" | "--param" => {
                passthrough.push(a.to_string());
                passthrough.push(args.value(a)?.to_string());
            }
            other => return Err(Failure::Usage(format!("unknown sweep option `{other}`"))),
        }
    }
    let out = out.ok_or_else(|| Failure::Usage("sweep needs --out DIR".into()))?;
    if jobs == 0 {
        return Err(Failure::Usage("--jobs must be >= 1".into()));
    }
    // Parse every run first, so a bad value fails before anything starts.
    let mut queue = Vec::new();
    for set in &sets {
        for f in &fs {
            for seed in &seeds {
                let name = format!("f{f}_set{set}_seed{seed}");
                let dir = out.join(&name);
                let mut a: Vec<String> =
                    ["--f", f, "--set", set, "--seed", seed, "--quiet", "--out"]
                        .iter()
                        .map(|s| s.to_string())
                        .collect();
                a.push(dir.display().to_string());
                a.extend(passthrough.iter().cloned());
                let mut opts = parse_run(&a)?.expect("run options");
                opts.skip_finished = true;
                opts.shared_process = jobs > 1;
                queue.push((name, dir, opts));
            }
        }
    }
    let total = queue.len();
    // Run in the order given (the workers pop from the back).
    queue.reverse();
    queue.retain(|(name, dir, _)| {
        let done = dir.join("summary.json").exists();
        if done {
            eprintln!("{name}: finished earlier, skipped");
        }
        !done
    });
    eprintln!(
        "sweep: {} runs to do of {total}, {jobs} at a time, into {}",
        queue.len(),
        out.display()
    );
    let queue = std::sync::Mutex::new(queue);
    let failures = std::sync::Mutex::new(Vec::new());
    std::thread::scope(|scope| {
        for _ in 0..jobs {
            scope.spawn(|| loop {
                let Some((name, dir, opts)) = queue.lock().unwrap().pop() else {
                    break;
                };
                // Another process (a second sweep over the same directory) may have finished
                // it meanwhile.
                if dir.join("summary.json").exists() {
                    eprintln!("{name}: finished meanwhile by another process, skipped");
                    continue;
                }
                let t = Instant::now();
                eprintln!("{name}: started");
                match execute(&opts, false) {
                    Ok(()) => eprintln!("{name}: done in {:.0} s", t.elapsed().as_secs_f64()),
                    Err(Failure::Busy(m)) => eprintln!("{name}: skipped: {m}"),
                    Err(Failure::Run(m) | Failure::Usage(m) | Failure::Input(m)) => {
                        eprintln!("{name}: FAILED: {m}");
                        failures.lock().unwrap().push(name);
                    }
                }
            });
        }
    });
    let failures = failures.into_inner().unwrap();
    if failures.is_empty() {
        Ok(())
    } else {
        Err(Failure::Run(format!(
            "{} runs failed: {}",
            failures.len(),
            failures.join(", ")
        )))
    }
}

/// How far back (wall-clock seconds) [`RateMeter::rate`] looks.
const RATE_WINDOW_SECONDS: f64 = 300.0;

/// A run's rate in steps per second over about the last [`RATE_WINDOW_SECONDS`], for the
/// progress line, `progress.txt` and the time left. A step costs in proportion to the grains
/// in the system, so a run that starts empty slows down as its pile grows. In a paper-length
/// run at f = 25 the mean since the start still read 3020 steps/s at 14 %, when the pile of
/// 1500 grains ran at 2100: it promised the end 1 h 20 min too soon. The recent rate follows
/// the pile.
struct RateMeter {
    /// (seconds since this process started, step reached), oldest first.
    samples: std::collections::VecDeque<(f64, u64)>,
    /// This process's first sample (a resumed run's mean counts only its own steps).
    first: (f64, u64),
}

impl RateMeter {
    fn new(seconds: f64, step: u64) -> Self {
        Self {
            samples: std::collections::VecDeque::from([(seconds, step)]),
            first: (seconds, step),
        }
    }

    /// Record that `step` was reached `seconds` after the process started.
    fn record(&mut self, seconds: f64, step: u64) {
        self.samples.push_back((seconds, step));
        // Keep one sample at least a window old, so the rate always spans a whole window
        // once the process has run that long (samples come once per chunk of steps, which
        // on a slow pile can be a minute apart).
        while self.samples.len() > 2 && seconds - self.samples[1].0 >= RATE_WINDOW_SECONDS {
            self.samples.pop_front();
        }
    }

    /// Steps per second from the oldest kept sample to the newest (0 before any step).
    fn rate(&self) -> f64 {
        let (t0, s0) = self.samples[0];
        let (t1, s1) = *self.samples.back().unwrap();
        (s1 - s0) as f64 / (t1 - t0).max(1e-9)
    }

    /// Steps per second since this process started.
    fn mean_rate(&self) -> f64 {
        let (t1, s1) = *self.samples.back().unwrap();
        (s1 - self.first.1) as f64 / (t1 - self.first.0).max(1e-9)
    }
}

/// One progress line; `rate`: recent steps per second ([`RateMeter::rate`]).
fn progress(world: &World, obs: &PileObserver, total: u64, rate: f64, terminal: bool) {
    let done = world.step_count() as f64 / total as f64;
    let eta = (total - world.step_count()) as f64 / rate.max(1e-9);
    let angle = obs
        .last_surface()
        .map_or("  -  ".to_string(), |m| format!("{:5.1}", m.angle_deg));
    let line = format!(
        "{:5.1}%  inserted {:6}  in system {:5}  left {:6}  t = {:7.2} s  angle {angle}°  {:7.0} steps/s  ETA {:5.0} s",
        100.0 * done,
        world.insertion_stats().inserted,
        world.particle_count(),
        world.outflow_total(),
        world.time(),
        rate,
        eta
    );
    if terminal {
        let width = 30;
        let filled = (done * width as f64) as usize;
        eprint!(
            "\r[{}{}] {line}",
            "#".repeat(filled),
            " ".repeat(width - filled)
        );
        let _ = std::io::stderr().flush();
    } else {
        eprintln!("{line}");
    }
}

/// What the summary takes from the count and surface series.
struct SeriesResults {
    steady: Option<SteadyState>,
    averages: Option<SurfaceAverages>,
    last: Option<SurfaceSample>,
}

impl SeriesResults {
    /// From the series files when the run streamed them (read back one at a time, the surface
    /// only from the steady start on, so the end of a long run does not hold both series),
    /// else from the observer's memory.
    fn of(obs: &mut PileObserver, files: Option<&mut RunSeries>) -> Result<SeriesResults, Failure> {
        use magpile::measure::steady_state::{
            average_surface, average_surface_series, detect_steady_state,
        };
        let Some(files) = files else {
            let (counts, surface) = obs.analysis_mut().take_series();
            let steady = detect_steady_state(&counts).ok();
            return Ok(SeriesResults {
                averages: steady
                    .as_ref()
                    .and_then(|s| average_surface(&surface, s.start_step).ok()),
                last: surface.last().copied(),
                steady,
            });
        };
        files.finish().map_err(Failure::Run)?;
        let steady = detect_steady_state(&files.read_counts().map_err(Failure::Run)?).ok();
        let from = steady.as_ref().map_or(u64::MAX, |s| s.start_step);
        // Only the steady part is read back, so it is what the averages take whole.
        let (angle, rough, last) = files.read_surface_from(from).map_err(Failure::Run)?;
        Ok(SeriesResults {
            averages: steady
                .as_ref()
                .and_then(|_| average_surface_series(angle, rough).ok()),
            last,
            steady,
        })
    }
}

/// Mean ± standard error, NaN when not available.
#[derive(Clone, Copy)]
struct Estimate {
    value: f64,
    error: f64,
}

struct Summary {
    fields: Vec<(String, Json)>,
    angle: Estimate,
    roughness: Estimate,
    particles_mean: f64,
    flow: Estimate,
    avalanche_count: usize,
    steady_start_step: Option<u64>,
    steady_reached: bool,
    drift_z: f64,
    last: Option<(f64, f64)>,
    ns_per_particle_step: f64,
}

#[derive(Clone)]
enum Json {
    Num(f64),
    Int(u64),
    Str(String),
    Bool(bool),
    Null,
}

impl Json {
    fn render(&self) -> String {
        match self {
            Json::Num(v) if v.is_finite() => format!("{v}"),
            Json::Num(_) | Json::Null => "null".into(),
            Json::Int(v) => v.to_string(),
            Json::Str(s) => json_string(s),
            Json::Bool(b) => b.to_string(),
        }
    }
}

fn json_string(s: &str) -> String {
    let mut out = String::from("\"");
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            c if (c as u32) < 0x20 => {
                let _ = write!(out, "\\u{:04x}", c as u32);
            }
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

impl Summary {
    fn new(
        opts: &RunOptions,
        world: &World,
        obs: &PileObserver,
        series: &SeriesResults,
        wall: f64,
        particle_steps: f64,
        peak_is_this_runs: bool,
    ) -> Summary {
        let nan = Estimate {
            value: f64::NAN,
            error: f64::NAN,
        };
        let steady = series.steady.clone();
        // The count must have stopped drifting (see magpile::measure::steady_state).
        let reached = steady
            .as_ref()
            .is_some_and(|s| s.drift_z.is_finite() && s.drift_z.abs() <= 3.0);
        let drift_z = steady.as_ref().map_or(f64::NAN, |s| s.drift_z);
        let last = series.last.as_ref();
        let (angle, roughness) = match &series.averages {
            Some(a) => (
                Estimate {
                    value: a.angle_deg.mean,
                    error: a.angle_deg.std_error,
                },
                Estimate {
                    value: a.roughness_d.mean,
                    error: a.roughness_d.std_error,
                },
            ),
            None => (nan, nan),
        };
        let particles_mean = steady.as_ref().map_or(f64::NAN, |s| s.level);
        // Completed avalanches that started in the steady state.
        let avalanches: Vec<_> = steady.as_ref().map_or_else(Vec::new, |s| {
            obs.analysis()
                .avalanches()
                .iter()
                .copied()
                .filter(|a| a.start_step >= s.start_step)
                .collect()
        });
        let flow = average_avalanche_flow(&avalanches, 2, u64::MAX)
            .map(|f| Estimate {
                value: f.flow_per_s,
                error: f.flow_std_error_per_s,
            })
            .unwrap_or(nan);
        let ns = wall * 1e9 / particle_steps.max(1.0);
        let cfg = world.config();
        let ins = world.insertion_stats();
        let fields = vec![
            ("f".into(), Json::Num(cfg.force_ratio)),
            ("set".into(), Json::Str(opts.set.to_string())),
            ("seed".into(), Json::Int(cfg.seed)),
            ("insertions".into(), Json::Int(cfg.insertion_count)),
            ("steps".into(), Json::Int(world.step_count())),
            ("simulated_seconds".into(), Json::Num(world.time())),
            ("wall_seconds".into(), Json::Num(wall)),
            ("ns_per_particle_step".into(), Json::Num(ns)),
            (
                "particles_final".into(),
                Json::Int(world.particle_count() as u64),
            ),
            ("particles_mean".into(), Json::Num(particles_mean)),
            ("steady_state_reached".into(), Json::Bool(reached)),
            ("steady_state_drift_z".into(), Json::Num(drift_z)),
            (
                "steady_state_start_step".into(),
                steady
                    .as_ref()
                    .map_or(Json::Null, |s| Json::Int(s.start_step)),
            ),
            ("outflow_total".into(), Json::Int(world.outflow_total())),
            ("angle_of_repose_deg".into(), Json::Num(angle.value)),
            ("angle_of_repose_err_deg".into(), Json::Num(angle.error)),
            ("roughness_d".into(), Json::Num(roughness.value)),
            ("roughness_err_d".into(), Json::Num(roughness.error)),
            (
                "angle_of_repose_last_deg".into(),
                Json::Num(last.map_or(f64::NAN, |m| m.angle_deg)),
            ),
            (
                "roughness_last_d".into(),
                Json::Num(last.map_or(f64::NAN, |m| m.roughness_d)),
            ),
            ("avalanche_count".into(), Json::Int(avalanches.len() as u64)),
            ("avalanche_flow_per_s".into(), Json::Num(flow.value)),
            ("avalanche_flow_err_per_s".into(), Json::Num(flow.error)),
            ("inserted".into(), Json::Int(ins.inserted)),
            (
                "postponed_insertions".into(),
                Json::Int(ins.postponed_insertions),
            ),
            (
                "shifted_insertions".into(),
                Json::Int(ins.shifted_insertions),
            ),
            (
                "surface_samples_without_surface".into(),
                Json::Int(obs.surface_failures()),
            ),
            (
                "damping_constant_s".into(),
                Json::Num(world.damping_constant()),
            ),
            (
                "magnetic_refresh_interval".into(),
                Json::Int(world.config().magnetic_refresh_interval),
            ),
            // How the dipole forces followed the grains, and the bound (m) of the bounded mode.
            (
                "dipole_update".into(),
                Json::Str(world.config().dipole_update.name().into()),
            ),
            (
                "dipole_displacement_bound_m".into(),
                Json::Num(world.config().dipole_displacement_bound),
            ),
            // The grains the run started from (`--pile`), or null for an empty box.
            (
                "initial_pile".into(),
                opts.initial
                    .as_ref()
                    .map_or(Json::Null, |(name, _)| Json::Str(name.clone())),
            ),
            // The removal rule as config.txt writes it (below_bottom, beyond_cutoff, false):
            // the model choice that most changes the avalanches above f ≈ 4.
            (
                "removal".into(),
                Json::Str(
                    world
                        .config()
                        .parameters()
                        .into_iter()
                        .find(|(k, _)| *k == "removal")
                        .map(|(_, v)| v)
                        .unwrap_or_default(),
                ),
            ),
            (
                "instruction_set".into(),
                Json::Str(magpile::instruction_set().into()),
            ),
            (
                "peak_rss_mib".into(),
                peak_rss_mib().map_or(Json::Null, Json::Num),
            ),
            (
                "peak_rss_scope".into(),
                Json::Str(
                    if peak_is_this_runs {
                        "this run"
                    } else {
                        "the process (other runs shared it, or it could not be reset)"
                    }
                    .into(),
                ),
            ),
            (
                "magpile_version".into(),
                Json::Str(env!("CARGO_PKG_VERSION").into()),
            ),
        ];
        Summary {
            fields,
            angle,
            roughness,
            particles_mean,
            flow,
            avalanche_count: avalanches.len(),
            steady_start_step: steady.map(|s| s.start_step),
            steady_reached: reached,
            drift_z,
            last: last.map(|m| (m.angle_deg, m.roughness_d)),
            ns_per_particle_step: ns,
        }
    }

    fn json(&self) -> String {
        let mut s = String::from("{\n");
        for (i, (k, v)) in self.fields.iter().enumerate() {
            let comma = if i + 1 < self.fields.len() { "," } else { "" };
            let _ = writeln!(s, "  {}: {}{comma}", json_string(k), v.render());
        }
        s.push_str("}\n");
        s
    }

    fn print(&self) {
        let get = |k: &str| {
            self.fields
                .iter()
                .find(|(n, _)| n == k)
                .map(|(_, v)| v.render())
                .unwrap_or_default()
        };
        println!(
            "steps {}  simulated {:.2} s  wall {:.1} s  ({:.0} ns per particle-step)",
            get("steps"),
            get("simulated_seconds").parse::<f64>().unwrap_or(0.0),
            get("wall_seconds").parse::<f64>().unwrap_or(0.0),
            self.ns_per_particle_step
        );
        println!(
            "inserted {}  in system {}  left (outflow) {}",
            get("inserted"),
            get("particles_final"),
            get("outflow_total")
        );
        if let Some((angle, rough)) = self.last {
            println!(
                "angle of repose  {angle:.2} deg now (last surface sample), roughness {rough:.3} D"
            );
        }
        match self.steady_start_step {
            Some(s) if self.steady_reached => println!(
                "steady state from step {s}: {:.1} particles on average",
                self.particles_mean
            ),
            Some(s) => println!(
                "steady state NOT reached: the particle count still drifts (z = {:.1}); \
                 the averages below are over steps >= {s} and biased — run longer",
                self.drift_z
            ),
            None => println!("steady state: not enough samples"),
        }
        if self.angle.value.is_finite() {
            println!(
                "angle of repose  {:.2} ± {:.2} deg (time average)",
                self.angle.value, self.angle.error
            );
            println!(
                "roughness        {:.3} ± {:.3} D (time average)",
                self.roughness.value, self.roughness.error
            );
        } else {
            println!("angle of repose  no time average (no surface samples in the steady part)");
        }
        if self.flow.value.is_finite() {
            println!(
                "avalanches       {} in the steady state, flow {:.0} ± {:.0} particles/s",
                self.avalanche_count, self.flow.value, self.flow.error
            );
        } else {
            // summary.json writes null for it.
            println!(
                "avalanches       {} in the steady state, no flow (it needs three of two or more grains whose durations grow with size)",
                self.avalanche_count
            );
        }
    }
}

fn write_file(path: PathBuf, content: &str) -> Result<(), Failure> {
    // Write then rename, so a reader never sees a half-written file.
    magpile::checkpoint::write_atomically(&path, content.as_bytes())
        .map_err(|e| Failure::Run(format!("cannot write {}: {e}", path.display())))
}

/// The run's `config.txt`: every parameter, as `Config::from_parameter_text` reads it back.
fn config_text(config: &Config, opts: &RunOptions) -> String {
    let mut text = format!(
        "# magpile {} configuration (set {}); rerun with --param NAME=VALUE\n",
        env!("CARGO_PKG_VERSION"),
        opts.set
    );
    if let Some((name, grains)) = &opts.initial {
        let _ = writeln!(
            text,
            "# started from the {} grains of --pile {name}",
            grains.len()
        );
    }
    for (k, v) in config.parameters() {
        let _ = writeln!(text, "{k} = {v}");
    }
    text
}

fn write_outputs(
    dir: &std::path::Path,
    opts: &RunOptions,
    world: &World,
    obs: &PileObserver,
    summary: &Summary,
) -> Result<(), Failure> {
    // counts.csv, surface.csv and outflow.csv were written as the run went (series.rs);
    // config.txt at its start, and again here.
    write_file(dir.join("config.txt"), &config_text(world.config(), opts))?;
    let mut av = String::from("start_step,end_step,size,duration_steps,duration_s\n");
    for a in obs.analysis().avalanches() {
        let _ = writeln!(
            av,
            "{},{},{},{},{}",
            a.start_step, a.end_step, a.size, a.duration_steps, a.duration_s
        );
    }
    write_file(dir.join("avalanches.csv"), &av)?;
    let snap = Snapshot::of(world);
    let mut fin = String::from("# x y r frozen id (m, m, m, 0/1, id): final snapshot\n");
    for (i, d) in snap.disks.iter().enumerate() {
        let _ = writeln!(
            fin,
            "{:e} {:e} {:e} {} {}",
            d.x, d.y, d.radius, snap.frozen[i] as u8, snap.ids[i]
        );
    }
    write_file(dir.join("final.txt"), &fin)?;
    write_file(dir.join("pile.svg"), &pile_svg(world, &snap))?;
    // Last: a run directory with a summary.json is complete (sweep skips it).
    write_file(dir.join("summary.json"), &summary.json())?;
    // A complete run has no progress to tell; a file that cannot be removed only misleads
    // `status` about a finished run, which it reports as done from the summary anyway.
    let _ = std::fs::remove_file(dir.join(PROGRESS_FILE));
    Ok(())
}

/// The file in which a running process tells its step and rate (for `magpile status`).
const PROGRESS_FILE: &str = "progress.txt";
/// How often (wall-clock seconds) the running process rewrites [`PROGRESS_FILE`].
const PROGRESS_FILE_SECONDS: f64 = 30.0;

/// Rewrite `dir/progress.txt` atomically (write, then rename): the step reached, the run's
/// total, the recent rate in steps per second (over about the last [`RATE_WINDOW_SECONDS`];
/// `status` takes the time left from it) and this process's mean rate since it started (a
/// resumed run's counts only its own steps).
fn write_progress_file(
    dir: &std::path::Path,
    step: u64,
    total_steps: u64,
    rate_meter: &RateMeter,
) -> Result<(), Failure> {
    let (rate, mean_rate) = (rate_meter.rate(), rate_meter.mean_rate());
    let now = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let text = format!(
        "# magpile run progress, rewritten every {PROGRESS_FILE_SECONDS} s by the running process\n\
         step = {step}\n\
         total_steps = {total_steps}\n\
         steps_per_second = {rate:.3}\n\
         steps_per_second_since_start = {mean_rate:.3}\n\
         updated_unix_seconds = {now}\n"
    );
    let tmp = dir.join(format!("{PROGRESS_FILE}.tmp"));
    std::fs::write(&tmp, text)
        .and_then(|_| std::fs::rename(&tmp, dir.join(PROGRESS_FILE)))
        .map_err(|e| Failure::Run(format!("cannot write {}: {e}", tmp.display())))
}

/// What a running process's `progress.txt` says, for `status`: the step it reached and the
/// time left in words, or None when the file is missing, unreadable, or older than the lock
/// (left by an earlier process).
fn time_left(dir: &std::path::Path) -> Option<(u64, String)> {
    let path = dir.join(PROGRESS_FILE);
    let modified = |p: std::path::PathBuf| std::fs::metadata(p).ok()?.modified().ok();
    if modified(path.clone())? < modified(dir.join("lock"))? {
        return None;
    }
    let text = std::fs::read_to_string(&path).ok()?;
    let value = |key: &str| -> Option<f64> {
        text.lines()
            .filter_map(|l| l.split_once('='))
            .find(|(k, _)| k.trim() == key)?
            .1
            .trim()
            .parse()
            .ok()
    };
    let (step, total, rate, updated) = (
        value("step")?,
        value("total_steps")?,
        value("steps_per_second")?,
        value("updated_unix_seconds")?,
    );
    if !(rate > 0.0 && total >= step) {
        return None;
    }
    let now = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .ok()?
        .as_secs_f64();
    let left = ((total - step) / rate - (now - updated).max(0.0)).max(0.0);
    let words = if left < 120.0 {
        format!("{left:.0} s")
    } else if left < 7200.0 {
        format!("{:.0} min", (left / 60.0).floor())
    } else {
        let minutes = (left / 60.0).floor() as u64;
        format!("{} h {} min", minutes / 60, minutes % 60)
    };
    Some((
        step as u64,
        format!("{rate:.0} steps/s, about {words} left"),
    ))
}

/// A snapshot from any code: disks (surface particles black, frozen grey, others blue) and the
/// fitted surface line (dashed red).
fn snapshot_svg(
    disks: &[Disk],
    frozen: Option<&[bool]>,
    surface: &[usize],
    line: Option<(f64, f64)>,
    length: f64,
    title: &str,
) -> String {
    let on_surface: std::collections::HashSet<usize> = surface.iter().copied().collect();
    let top = disks
        .iter()
        .map(|d| d.y + d.radius)
        .fold(length * 0.3, f64::max);
    let right = disks.iter().map(|d| d.x + d.radius).fold(length, f64::max);
    let bottom = disks.iter().map(|d| d.y - d.radius).fold(0.0, f64::min);
    let (x0, x1, y0, y1) = (-0.5e-3, right + 0.5e-3, bottom - 0.5e-3, top + 1.5e-3);
    let scale = 1200.0 / (x1 - x0);
    let (w, h) = ((x1 - x0) * scale, (y1 - y0) * scale);
    let px = |x: f64| (x - x0) * scale;
    let py = |y: f64| (y1 - y) * scale;
    let mut s = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w:.0}\" height=\"{h:.0}\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n\
         <line x1=\"{:.1}\" y1=\"{:.1}\" x2=\"{:.1}\" y2=\"{:.1}\" stroke=\"black\" stroke-width=\"2\"/>\n\
         <line x1=\"{:.1}\" y1=\"{:.1}\" x2=\"{:.1}\" y2=\"{:.1}\" stroke=\"black\" stroke-width=\"2\"/>\n\
         <text x=\"10\" y=\"24\" font-family=\"sans-serif\" font-size=\"20\">{}</text>\n",
        px(0.0), py(0.0), px(length), py(0.0), px(0.0), py(0.0), px(0.0), py(top),
        title.replace('&', "&amp;").replace('<', "&lt;")
    );
    for (i, d) in disks.iter().enumerate() {
        let fill = if on_surface.contains(&i) {
            "black"
        } else if frozen.is_some_and(|f| f[i]) {
            "#999999"
        } else {
            "#8fb8e8"
        };
        let _ = writeln!(
            s,
            "<circle cx=\"{:.1}\" cy=\"{:.1}\" r=\"{:.2}\" fill=\"{fill}\" stroke=\"#335\" stroke-width=\"0.4\"/>",
            px(d.x), py(d.y), d.radius * scale
        );
    }
    if let Some((a, b)) = line {
        let _ = writeln!(
            s,
            "<line x1=\"{:.1}\" y1=\"{:.1}\" x2=\"{:.1}\" y2=\"{:.1}\" stroke=\"red\" stroke-width=\"1.5\" stroke-dasharray=\"8 4\"/>",
            px(0.0), py(a), px(length), py(a + b * length)
        );
    }
    s.push_str("</svg>\n");
    s
}

/// The paper's Fig. 1 for the current state: grains (frozen base grey, surface particles of
/// the top-surface rule black, the rest blue), the fitted surface line (red), and the normal
/// contact forces as lines between centres whose width follows the force.
fn pile_svg(world: &World, snap: &Snapshot) -> String {
    let measured = snap
        .measure_surface(None, AlphaMode::General, &SurfaceOptions::default())
        .ok();
    let surface: std::collections::HashSet<usize> = measured
        .as_ref()
        .map(|m| m.surface.iter().copied().collect())
        .unwrap_or_default();
    let length = world.bottom_length();
    let cut = world.config().magnetic_cutoff();
    let top = snap
        .disks
        .iter()
        .map(|d| d.y + d.radius)
        .fold(length * 0.3, f64::max);
    let (x0, x1, y0, y1) = (-0.5e-3, length + cut, -cut.min(top * 0.2), top + 1e-3);
    let scale = 1200.0 / (x1 - x0);
    let (w, h) = ((x1 - x0) * scale, (y1 - y0) * scale);
    let px = |x: f64| (x - x0) * scale;
    let py = |y: f64| (y1 - y) * scale;
    let mut s = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w:.0}\" height=\"{h:.0}\" viewBox=\"0 0 {w:.1} {h:.1}\">\n\
         <rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n\
         <line x1=\"{:.1}\" y1=\"{:.1}\" x2=\"{:.1}\" y2=\"{:.1}\" stroke=\"black\" stroke-width=\"2\"/>\n\
         <line x1=\"{:.1}\" y1=\"{:.1}\" x2=\"{:.1}\" y2=\"{:.1}\" stroke=\"black\" stroke-width=\"2\"/>\n",
        px(0.0), py(0.0), px(length), py(0.0), px(0.0), py(0.0), px(0.0), py(top)
    );
    for (i, d) in snap.disks.iter().enumerate() {
        let fill = if surface.contains(&i) {
            "black"
        } else if snap.frozen[i] {
            "#999999"
        } else if snap.in_flight[i] {
            "#f0a000"
        } else {
            "#8fb8e8"
        };
        let _ = writeln!(
            s,
            "<circle cx=\"{:.1}\" cy=\"{:.1}\" r=\"{:.2}\" fill=\"{fill}\" stroke=\"#335\" stroke-width=\"0.4\"/>",
            px(d.x),
            py(d.y),
            d.radius * scale
        );
    }
    let index: std::collections::HashMap<u64, usize> = snap
        .ids
        .iter()
        .enumerate()
        .map(|(i, &id)| (id, i))
        .collect();
    let contacts = world.contacts();
    let fmax = contacts
        .iter()
        .map(|c| c.normal_force)
        .fold(1e-30, f64::max);
    for c in contacts {
        if let (Some(&a), Some(&b)) = (index.get(&c.a), index.get(&c.b)) {
            let (da, db) = (snap.disks[a], snap.disks[b]);
            let width = 0.3 + 3.5 * c.normal_force / fmax;
            let _ = writeln!(
                s,
                "<line x1=\"{:.1}\" y1=\"{:.1}\" x2=\"{:.1}\" y2=\"{:.1}\" stroke=\"#c02020\" stroke-width=\"{width:.2}\" stroke-linecap=\"round\"/>",
                px(da.x), py(da.y), px(db.x), py(db.y)
            );
        }
    }
    if let Some(m) = &measured {
        let (xa, xb) = (0.0, length);
        let _ = writeln!(
            s,
            "<line x1=\"{:.1}\" y1=\"{:.1}\" x2=\"{:.1}\" y2=\"{:.1}\" stroke=\"red\" stroke-width=\"1.5\" stroke-dasharray=\"8 4\"/>",
            px(xa), py(m.line.intercept + m.line.slope * xa), px(xb), py(m.line.intercept + m.line.slope * xb)
        );
        let _ = writeln!(
            s,
            "<text x=\"{:.0}\" y=\"30\" font-family=\"sans-serif\" font-size=\"22\">f = {}, t = {:.2} s, {} grains, angle of repose {:.1}°, roughness {:.2} D</text>",
            px(length * 0.35), world.config().force_ratio, world.time(), snap.disks.len(), m.angle_deg, m.roughness_d
        );
    }
    s.push_str("</svg>\n");
    s
}

// ---------------------------------------------------------------------------------------
// surface

fn surface(args: &[String]) -> Result<(), Failure> {
    let mut alpha = None;
    let mut mode = AlphaMode::General;
    let mut bottom_length = None;
    let mut svg: Option<PathBuf> = None;
    let mut file = None;
    let mut args = ArgWalk::new(args);
    while let Some(a) = args.next_arg() {
        match a {
            "--alpha" => {
                let v: f64 = args.number(a)?;
                if v.is_nan() || v < 0.0 {
                    return Err(Failure::Usage(format!(
                        "--alpha must be >= 0 (m²), got {v}"
                    )));
                }
                alpha = Some(v)
            }
            "--mode" => {
                mode = match args.value(a)? {
                    "general" => AlphaMode::General,
                    "regularized" => AlphaMode::Regularized,
                    m => {
                        return Err(Failure::Usage(format!(
                            "--mode must be general or regularized, got `{m}`"
                        )))
                    }
                }
            }
            "--svg" => svg = Some(PathBuf::from(args.value(a)?)),
            "--bottom-length" => bottom_length = Some(args.number::<f64>(a)?),
            "--help" | "-h" => {
                print!("{USAGE}");
                return Ok(());
            }
            f if !f.starts_with("--") && file.is_none() => file = Some(f.to_string()),
            other => return Err(Failure::Usage(format!("unexpected argument `{other}`"))),
        }
    }
    let file = file.ok_or_else(|| Failure::Usage("surface needs a FILE".into()))?;
    // `x y r [frozen [id]]` columns or a LAMMPS dump (`magpile::measure::snapshot`).
    let snapshot = magpile::measure::snapshot::read_snapshot(std::path::Path::new(&file))
        .map_err(|e| Failure::Input(e.message().to_string()))?;
    let (disks, frozen) = (snapshot.disks, snapshot.frozen);
    let alpha = alpha.unwrap_or_else(|| default_alpha(&disks));
    let shape =
        AlphaShape::new(&disks, alpha, mode).map_err(|e| Failure::Input(format!("{file}: {e}")))?;
    let boundary = shape.boundary_vertices();
    let mean_d = magpile::measure::surface::mean_diameter(&disks);
    let geometry = PileGeometry {
        left_wall_x: 0.0,
        bottom_y: 0.0,
        bottom_length: bottom_length.unwrap_or(51.25 * mean_d),
    };
    let input = SurfaceInput {
        disks: &disks,
        frozen: frozen.as_deref(),
        in_flight: None,
        geometry,
    };
    let measured: Result<SurfaceMeasurement, _> =
        measure_surface(&input, &boundary, &SurfaceOptions::default());
    let list = |v: &[usize]| {
        v.iter()
            .map(|i| i.to_string())
            .collect::<Vec<_>>()
            .join(", ")
    };
    let mut o = BTreeMap::new();
    o.insert("alpha_m2", Json::Num(alpha).render());
    o.insert(
        "mode",
        json_string(if mode == AlphaMode::General {
            "general"
        } else {
            "regularized"
        }),
    );
    o.insert("boundary", format!("[{}]", list(&boundary)));
    o.insert("mean_diameter_m", Json::Num(mean_d).render());
    o.insert(
        "bottom_length_m",
        Json::Num(geometry.bottom_length).render(),
    );
    match &measured {
        Ok(m) => {
            let mut ascending = m.surface.clone();
            ascending.sort_unstable();
            o.insert("surface", format!("[{}]", list(&ascending)));
            o.insert("angle_deg", Json::Num(m.angle_deg).render());
            o.insert("roughness_d", Json::Num(m.roughness_d).render());
            o.insert("error", "null".into());
        }
        Err(e) => {
            o.insert("surface", "[]".into());
            o.insert("angle_deg", "null".into());
            o.insert("roughness_d", "null".into());
            o.insert("error", json_string(&e.to_string()));
        }
    }
    if let Some(path) = &svg {
        let title = match &measured {
            Ok(m) => format!(
                "{file}: angle of repose {:.1}°, roughness {:.2} D",
                m.angle_deg, m.roughness_d
            ),
            Err(e) => format!("{file}: {e}"),
        };
        let picture = snapshot_svg(
            &disks,
            frozen.as_deref(),
            measured
                .as_ref()
                .map(|m| m.surface.as_slice())
                .unwrap_or(&[]),
            measured
                .as_ref()
                .ok()
                .map(|m| (m.line.intercept, m.line.slope)),
            geometry.bottom_length,
            &title,
        );
        write_file(path.clone(), &picture)?;
    }
    let body: Vec<String> = o
        .iter()
        .map(|(k, v)| format!("  {}: {v}", json_string(k)))
        .collect();
    println!("{{\n{}\n}}", body.join(",\n"));
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::{ArgWalk, Failure, RateMeter};

    /// Every command reads its flags through `ArgWalk`: a value is the next argument whatever
    /// it looks like, a missing one or a bad number is a usage error naming the flag.
    #[test]
    fn a_flag_takes_the_next_argument_as_its_value() {
        let args: Vec<String> = ["--f", "-1.5", "--out", "--dir", "--seed", "x", "--jobs"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        let mut walk = ArgWalk::new(&args);
        let usage = |r: Result<_, Failure>| match r {
            Err(Failure::Usage(m)) => m,
            _ => panic!("not a usage error"),
        };
        assert_eq!(walk.next_arg(), Some("--f"));
        assert_eq!(walk.number::<f64>("--f").ok(), Some(-1.5));
        assert_eq!(walk.next_arg(), Some("--out"));
        assert_eq!(walk.value("--out").ok(), Some("--dir"));
        assert_eq!(walk.next_arg(), Some("--seed"));
        assert_eq!(
            usage(walk.number::<u64>("--seed").map(|_| ())),
            "--seed: `x` is not a valid number"
        );
        assert_eq!(walk.next_arg(), Some("--jobs"));
        assert_eq!(
            usage(walk.value("--jobs").map(|_| ())),
            "--jobs needs a value"
        );
        assert_eq!(walk.next_arg(), None);
    }

    /// The rate spans the last window, not the process's whole life: 1000 steps/s for 600 s,
    /// then 100 steps/s. Samples come every 60 s, so once 360 s of the slow part have passed
    /// the kept span (from the newest sample at least a window old, to now) holds only slow
    /// steps.
    #[test]
    fn rate_meter_follows_a_slowing_run() {
        let mut m = RateMeter::new(0.0, 5_000);
        assert_eq!(m.rate(), 0.0);
        let mut step = 5_000;
        for i in 1..=10 {
            step += 60_000;
            m.record(60.0 * i as f64, step);
        }
        assert_eq!(m.rate(), 1000.0);
        for i in 11..=16 {
            step += 6_000;
            m.record(60.0 * i as f64, step);
        }
        // Exactly 100 steps/s: the kept span is t = 660 to 960 s, all of it slow.
        assert_eq!(m.rate(), 100.0);
        // The mean since the start keeps the fast part: (600 000 + 36 000) / 960 s.
        assert_eq!(m.mean_rate(), 636_000.0 / 960.0);
    }
}
