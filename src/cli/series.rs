//! A run's time series on disk, appended as the run goes so that its memory does not grow
//! with its length (a paper run records 72 000 count and surface samples, a long f = 0 run
//! 864 000):
//!
//! * `counts.csv`: `step,particles` — particles in the system every sample interval;
//! * `surface.csv`: `step,angle_of_repose_deg,roughness_d` — every successful surface
//!   measurement (degrees, mean diameters);
//! * `outflow.csv`: `particle_id,step` — every grain that left the system.
//!
//! Numbers are written in Rust's shortest round-trip form, so reading a file back gives the
//! bits that were recorded. A checkpoint records each file's length and the FNV-1a hash of
//! its bytes ([`Mark`]). A resumed run first checks that every file still starts with exactly
//! those bytes (an error names the file otherwise, and nothing is touched), then cuts off what
//! was written after the checkpoint (the resumed run writes it again, identically) and
//! appends.

use std::fs::{File, OpenOptions};
use std::io::{BufRead, BufReader, BufWriter, Read, Seek, Write};
use std::path::{Path, PathBuf};

use magpile::checkpoint::{Fnv1a, Reader, Writer};
use magpile::measure::avalanches::OutflowEvent;
use magpile::measure::steady_state::SurfaceSample;

const COUNTS: (&str, &str) = ("counts.csv", "step,particles\n");
const SURFACE: (&str, &str) = ("surface.csv", "step,angle_of_repose_deg,roughness_d\n");
const OUTFLOW: (&str, &str) = ("outflow.csv", "particle_id,step\n");

/// How far a series file had been written at a checkpoint: its length (bytes) and the
/// FNV-1a hash of those bytes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Mark {
    len: u64,
    hash: u64,
}

impl Mark {
    pub fn save(&self, w: &mut Writer) {
        w.u64(self.len);
        w.u64(self.hash);
    }

    pub fn load(r: &mut Reader) -> magpile::Result<Mark> {
        Ok(Mark {
            len: r.u64("series mark")?,
            hash: r.u64("series mark")?,
        })
    }
}

/// One series file open for appending, with the length and hash of what it holds.
struct SeriesFile {
    path: PathBuf,
    out: BufWriter<File>,
    len: u64,
    hash: Fnv1a,
}

fn io_error(path: &Path, e: std::io::Error) -> String {
    format!("cannot write {}: {e}", path.display())
}

impl SeriesFile {
    /// A new file holding only `header` (an existing file is replaced).
    fn create(dir: &Path, (name, header): (&str, &str)) -> Result<SeriesFile, String> {
        let path = dir.join(name);
        let file = File::create(&path).map_err(|e| io_error(&path, e))?;
        let mut s = SeriesFile {
            path,
            out: BufWriter::new(file),
            len: 0,
            hash: Fnv1a::default(),
        };
        s.append(header)?;
        Ok(s)
    }

    fn append(&mut self, text: &str) -> Result<(), String> {
        self.out
            .write_all(text.as_bytes())
            .map_err(|e| io_error(&self.path, e))?;
        self.len += text.len() as u64;
        self.hash.update(text.as_bytes());
        Ok(())
    }

    /// Flushes and syncs to disk, and returns how far the file is written.
    fn mark(&mut self) -> Result<Mark, String> {
        self.out.flush().map_err(|e| io_error(&self.path, e))?;
        self.out
            .get_ref()
            .sync_data()
            .map_err(|e| io_error(&self.path, e))?;
        Ok(Mark {
            len: self.len,
            hash: self.hash.value(),
        })
    }

    /// Reopens a file for appending after its first `mark.len` bytes, which were checked
    /// by [`read_checked`]; the bytes after them are cut off.
    fn reopen(dir: &Path, (name, _): (&str, &str), mark: Mark) -> Result<SeriesFile, String> {
        let path = dir.join(name);
        let mut file = OpenOptions::new()
            .write(true)
            .open(&path)
            .map_err(|e| io_error(&path, e))?;
        file.set_len(mark.len).map_err(|e| io_error(&path, e))?;
        file.seek(std::io::SeekFrom::End(0))
            .map_err(|e| io_error(&path, e))?;
        Ok(SeriesFile {
            path,
            out: BufWriter::new(file),
            len: mark.len,
            // FNV-1a's state is its value: appending continues the hash of the kept bytes.
            hash: Fnv1a::from_value(mark.hash),
        })
    }
}

/// Reads the first `upto` bytes of `dir/name` line by line, checking that they hash to
/// `expect` (when given) and that the header is `header`, and hands every data line (without
/// its newline) to `line`. A changed file is reported as changed, even if the change also
/// breaks a line.
fn read_checked(
    dir: &Path,
    (name, header): (&str, &str),
    upto: u64,
    expect: Option<u64>,
    mut line: impl FnMut(&str) -> Result<(), String>,
) -> Result<(), String> {
    let path = dir.join(name);
    let file = File::open(&path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let size = file
        .metadata()
        .map_err(|e| format!("cannot read {}: {e}", path.display()))?
        .len();
    if size < upto {
        return Err(format!(
            "{} holds {size} bytes, the checkpoint recorded {upto}: the file was cut or replaced",
            path.display()
        ));
    }
    let mut reader = BufReader::new(file.take(upto));
    let mut hash = Fnv1a::default();
    let mut buf = String::new();
    let mut number = 0;
    let mut first_error = None;
    loop {
        buf.clear();
        let n = reader
            .read_line(&mut buf)
            .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        if n == 0 {
            break;
        }
        hash.update(buf.as_bytes());
        number += 1;
        if first_error.is_some() {
            continue;
        }
        let parsed = if number == 1 {
            if buf == header {
                Ok(())
            } else {
                Err(format!(
                    "the first line is not the header `{}`",
                    header.trim_end()
                ))
            }
        } else {
            match buf.strip_suffix('\n') {
                Some(text) => line(text),
                None => Err("cut short (no newline)".to_string()),
            }
        };
        if let Err(m) = parsed {
            first_error = Some(format!("{}: line {number}: {m}", path.display()));
        }
    }
    if expect.is_some_and(|h| h != hash.value()) {
        return Err(format!(
            "{} does not hold what was written to it (its first {upto} bytes changed)",
            path.display()
        ));
    }
    first_error.map_or(Ok(()), Err)
}

fn fields<const N: usize>(text: &str) -> Result<[&str; N], String> {
    let v: Vec<&str> = text.split(',').collect();
    v.try_into()
        .map_err(|_| format!("expected {N} comma-separated fields, got `{text}`"))
}

fn num<T: std::str::FromStr>(s: &str) -> Result<T, String> {
    s.parse()
        .map_err(|_| format!("`{s}` is not a number of the expected kind"))
}

fn surface_sample(text: &str) -> Result<SurfaceSample, String> {
    let [s, a, r] = fields(text)?;
    Ok(SurfaceSample {
        step: num(s)?,
        angle_deg: num(a)?,
        roughness_d: num(r)?,
    })
}

/// What a run directory's series files hold.
#[derive(Default)]
pub struct SeriesData {
    /// `(step, particles)` (steps, particles).
    pub counts: Vec<(u64, u64)>,
    /// Surface samples.
    pub surface: Vec<SurfaceSample>,
    /// Outflow events.
    pub outflow: Vec<OutflowEvent>,
}

/// The three series files of a run directory, open for appending.
pub struct RunSeries {
    dir: PathBuf,
    counts: SeriesFile,
    surface: SeriesFile,
    outflow: SeriesFile,
}

impl RunSeries {
    /// New, empty series files in `dir` (replacing any that are there).
    pub fn create(dir: &Path) -> Result<RunSeries, String> {
        Ok(RunSeries {
            dir: dir.to_path_buf(),
            counts: SeriesFile::create(dir, COUNTS)?,
            surface: SeriesFile::create(dir, SURFACE)?,
            outflow: SeriesFile::create(dir, OUTFLOW)?,
        })
    }

    /// Appends records (buffered; [`RunSeries::marks`] puts them on disk).
    pub fn append(
        &mut self,
        counts: &[(u64, u64)],
        surface: &[SurfaceSample],
        outflow: &[OutflowEvent],
    ) -> Result<(), String> {
        use std::fmt::Write as _;
        let mut s = String::new();
        for (step, n) in counts {
            let _ = writeln!(s, "{step},{n}");
        }
        self.counts.append(&s)?;
        s.clear();
        for m in surface {
            let _ = writeln!(s, "{},{},{}", m.step, m.angle_deg, m.roughness_d);
        }
        self.surface.append(&s)?;
        s.clear();
        for e in outflow {
            let _ = writeln!(s, "{},{}", e.particle_id, e.step);
        }
        self.outflow.append(&s)
    }

    /// Puts everything appended on disk (flushed and synced) and returns how far each file
    /// is written, for a checkpoint: counts, surface, outflow.
    pub fn marks(&mut self) -> Result<[Mark; 3], String> {
        Ok([
            self.counts.mark()?,
            self.surface.mark()?,
            self.outflow.mark()?,
        ])
    }

    /// Reads back the count series written so far (after putting it on disk), checking that
    /// the file holds what was written.
    pub fn read_counts(&mut self) -> Result<Vec<(u64, u64)>, String> {
        let mark = self.counts.mark()?;
        let mut counts = Vec::new();
        // Checked against the hash of what this process wrote: a file changed under a running
        // run is refused, not summarised.
        read_checked(&self.dir, COUNTS, mark.len, Some(mark.hash), |t| {
            let [s, n] = fields(t)?;
            counts.push((num(s)?, num(n)?));
            Ok(())
        })?;
        Ok(counts)
    }

    /// Reads back the angles (degrees) and roughnesses (mean diameters) of the surface samples
    /// written so far from step `from_step` on (after putting them on disk, checking that the
    /// file holds what was written), and the last sample of all. Two series of numbers, not
    /// the samples: what the averages need, in a third less memory.
    #[allow(clippy::type_complexity)]
    pub fn read_surface_from(
        &mut self,
        from_step: u64,
    ) -> Result<(Vec<f64>, Vec<f64>, Option<SurfaceSample>), String> {
        let mark = self.surface.mark()?;
        let (mut angle, mut rough, mut last) = (Vec::new(), Vec::new(), None);
        read_checked(&self.dir, SURFACE, mark.len, Some(mark.hash), |t| {
            let sample = surface_sample(t)?;
            if sample.step >= from_step {
                angle.push(sample.angle_deg);
                rough.push(sample.roughness_d);
            }
            last = Some(sample);
            Ok(())
        })?;
        Ok((angle, rough, last))
    }

    /// Puts everything on disk (the end of a run).
    pub fn finish(&mut self) -> Result<(), String> {
        self.marks().map(|_| ())
    }

    /// Resumes the series of `dir` at a checkpoint's `marks`: checks every file's first bytes
    /// against its mark (nothing is changed if one fails), cuts off what follows, and returns
    /// the files open for appending together with what they hold.
    pub fn resume(dir: &Path, marks: [Mark; 3]) -> Result<(RunSeries, SeriesData), String> {
        let data = read(dir, marks)?;
        let series = RunSeries {
            dir: dir.to_path_buf(),
            counts: SeriesFile::reopen(dir, COUNTS, marks[0])?,
            surface: SeriesFile::reopen(dir, SURFACE, marks[1])?,
            outflow: SeriesFile::reopen(dir, OUTFLOW, marks[2])?,
        };
        Ok((series, data))
    }
}

/// Parses the first `marks[i].len` bytes of each series file of `dir` and checks their
/// hashes.
fn read(dir: &Path, marks: [Mark; 3]) -> Result<SeriesData, String> {
    let mut data = SeriesData::default();
    let hash = |m: Mark| Some(m.hash);
    read_checked(dir, COUNTS, marks[0].len, hash(marks[0]), |t| {
        let [s, n] = fields(t)?;
        data.counts.push((num(s)?, num(n)?));
        Ok(())
    })?;
    read_checked(dir, SURFACE, marks[1].len, hash(marks[1]), |t| {
        data.surface.push(surface_sample(t)?);
        Ok(())
    })?;
    read_checked(dir, OUTFLOW, marks[2].len, hash(marks[2]), |t| {
        let [id, s] = fields(t)?;
        data.outflow.push(OutflowEvent {
            particle_id: num(id)?,
            step: num(s)?,
        });
        Ok(())
    })?;
    Ok(data)
}
