//! Reading snapshots: the disks of a pile from a text file written by magpile or by a peer.
//!
//! Two layouts are read, told apart by the first non-blank character:
//! * **columns**: one disk per line, `x y r [frozen [id]]` (m, m, m, 0/1, a non-negative
//!   integer), separated by whitespace or commas; `#` starts a comment. Every line has the same
//!   number of columns. This is magpile's `final.txt` (`x y r frozen id`), and what the peer
//!   harness writes.
//! * **a LAMMPS or LIGGGHTS text dump** (the file starts with `ITEM:`): columns `x`/`xu`,
//!   `y`/`yu` and `radius` (or `diameter`) of `ITEM: ATOMS`, and `id` when present. With several
//!   snapshots in the file, the last one is read.
//!
//! Every value is checked (a number, finite, a positive radius, a 0/1 flag); an error names
//! the line (1-based) and quotes it, and nothing is returned in part.

use super::Disk;
use crate::error::{Error, Result};
use crate::world::ParticleState;

/// The disks of one snapshot, with the per-disk columns the file had.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Snapshot {
    /// Centres and radii (m), in the file's order.
    pub disks: Vec<Disk>,
    /// Per disk: stuck to the bottom (`frozen` column), if the file has that column.
    pub frozen: Option<Vec<bool>>,
    /// Per disk: the grain's id (`id` column), if the file has that column.
    pub ids: Option<Vec<u64>>,
}

impl Snapshot {
    /// The disks as grains at rest, for [`crate::World::from_snapshot`]: velocities, spins and
    /// forces zero, ids from the file (or the line index when it has none), frozen from the
    /// file (or `false` when it has no such column).
    pub fn grains_at_rest(&self) -> Vec<ParticleState> {
        self.disks
            .iter()
            .enumerate()
            .map(|(k, d)| ParticleState {
                id: self.ids.as_ref().map_or(k as u64, |ids| ids[k]),
                x: d.x,
                y: d.y,
                vx: 0.0,
                vy: 0.0,
                omega: 0.0,
                diameter: 2.0 * d.radius,
                fx: 0.0,
                fy: 0.0,
                frozen: self.frozen.as_ref().is_some_and(|f| f[k]),
            })
            .collect()
    }
}

/// Reads the snapshot in the file at `path` (either layout).
///
/// # Errors
/// [`Error::InvalidArgument`] if the file cannot be read or is malformed; the message starts
/// with `path` and, for a bad line, its number (`path:LINE: why: \`line\``).
pub fn read_snapshot(path: &std::path::Path) -> Result<Snapshot> {
    let source = path.display().to_string();
    let text = std::fs::read_to_string(path)
        .map_err(|e| Error::InvalidArgument(format!("cannot read {source}: {e}")))?;
    parse_snapshot(&text, &source)
}

/// Parses a snapshot from `text` (either layout); `source` names it in error messages.
///
/// # Errors
/// [`Error::InvalidArgument`] for a malformed snapshot, as [`read_snapshot`].
pub fn parse_snapshot(text: &str, source: &str) -> Result<Snapshot> {
    if text.trim_start().starts_with("ITEM:") {
        parse_lammps_dump(text, source)
    } else {
        parse_columns(text, source)
    }
}

fn parse_columns(text: &str, source: &str) -> Result<Snapshot> {
    let mut disks = Vec::new();
    let (mut frozen, mut ids) = (Vec::new(), Vec::new());
    let mut columns = None;
    for (lineno, line) in text.lines().enumerate() {
        let line = line.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let cols: Vec<&str> = line
            .split(|c: char| c.is_whitespace() || c == ',')
            .filter(|s| !s.is_empty())
            .collect();
        let bad = |why: String| {
            Error::InvalidArgument(format!("{source}:{}: {why}: `{line}`", lineno + 1))
        };
        if !(3..=5).contains(&cols.len()) {
            return Err(bad(format!(
                "expected 3 to 5 columns (x y r [frozen [id]]), found {}",
                cols.len()
            )));
        }
        if *columns.get_or_insert(cols.len()) != cols.len() {
            return Err(bad("every line must have the same number of columns".into()));
        }
        let mut v = [0.0; 3];
        for k in 0..3 {
            v[k] = cols[k]
                .parse::<f64>()
                .map_err(|_| bad(format!("column {} is not a number", k + 1)))?;
            if !v[k].is_finite() {
                return Err(bad(format!("column {} is not finite", k + 1)));
            }
        }
        if v[2] <= 0.0 {
            return Err(bad("radius must be > 0".into()));
        }
        if cols.len() >= 4 {
            frozen.push(match cols[3] {
                "0" => false,
                "1" => true,
                _ => return Err(bad("frozen flag must be 0 or 1".into())),
            });
        }
        if cols.len() == 5 {
            ids.push(
                cols[4]
                    .parse::<u64>()
                    .map_err(|_| bad("id must be a non-negative integer".into()))?,
            );
        }
        disks.push(Disk {
            x: v[0],
            y: v[1],
            radius: v[2],
        });
    }
    if disks.is_empty() {
        return Err(Error::InvalidArgument(format!("{source}: no disks")));
    }
    let columns = columns.unwrap_or(3);
    Ok(Snapshot {
        disks,
        frozen: (columns >= 4).then_some(frozen),
        ids: (columns == 5).then_some(ids),
    })
}

fn parse_lammps_dump(text: &str, source: &str) -> Result<Snapshot> {
    let lines: Vec<&str> = text.lines().collect();
    let bad = |i: usize, why: String| {
        Error::InvalidArgument(format!(
            "{source}:{}: {why}: `{}`",
            i + 1,
            lines.get(i).unwrap_or(&"").trim()
        ))
    };
    let mut last = None;
    let mut i = 0;
    while i < lines.len() {
        if lines[i].trim() != "ITEM: NUMBER OF ATOMS" {
            i += 1;
            continue;
        }
        let n: usize = lines
            .get(i + 1)
            .and_then(|v| v.trim().parse().ok())
            .ok_or_else(|| bad(i + 1, "expected the number of atoms".into()))?;
        // The ATOMS header of this snapshot.
        let mut j = i + 2;
        while j < lines.len() && !lines[j].trim_start().starts_with("ITEM: ATOMS") {
            j += 1;
        }
        if j == lines.len() {
            return Err(bad(
                i,
                "no `ITEM: ATOMS` line after the number of atoms".into(),
            ));
        }
        let cols: Vec<&str> = lines[j].trim()["ITEM: ATOMS".len()..]
            .split_whitespace()
            .collect();
        let find = |names: &[&str]| cols.iter().position(|c| names.contains(c));
        let cx = find(&["x", "xu"]).ok_or_else(|| bad(j, "no x column".into()))?;
        let cy = find(&["y", "yu"]).ok_or_else(|| bad(j, "no y column".into()))?;
        let (cr, half) = match (find(&["radius"]), find(&["diameter"])) {
            (Some(c), _) => (c, false),
            (None, Some(c)) => (c, true),
            _ => return Err(bad(j, "no radius or diameter column".into())),
        };
        let cid = find(&["id"]);
        // The count is the file's word: it must not size an allocation beyond the rows the
        // file holds (a count of 10^12 or 2^64 − 1 is malformed input, not a reason to abort).
        let rows = lines.len() - (j + 1);
        if n > rows {
            return Err(bad(i + 1, format!("file ends after {rows} of {n} atoms")));
        }
        let mut disks = Vec::with_capacity(n);
        let mut ids = Vec::with_capacity(if cid.is_some() { n } else { 0 });
        for k in 0..n {
            let row = j + 1 + k;
            let line = lines
                .get(row)
                .ok_or_else(|| bad(row, format!("file ends after {k} of {n} atoms")))?;
            let v: Vec<&str> = line.split_whitespace().collect();
            let get = |c: usize, name: &str| -> Result<f64> {
                let x: f64 = v
                    .get(c)
                    .and_then(|s| s.parse().ok())
                    .ok_or_else(|| bad(row, format!("column {name} is missing or not a number")))?;
                if x.is_finite() {
                    Ok(x)
                } else {
                    Err(bad(row, format!("column {name} is not finite")))
                }
            };
            let r = get(cr, "radius")? * if half { 0.5 } else { 1.0 };
            if r <= 0.0 {
                return Err(bad(row, "radius must be > 0".into()));
            }
            if let Some(c) = cid {
                ids.push(
                    v.get(c)
                        .and_then(|s| s.parse::<u64>().ok())
                        .ok_or_else(|| {
                            bad(
                                row,
                                "column id is missing or not a non-negative integer".into(),
                            )
                        })?,
                );
            }
            disks.push(Disk {
                x: get(cx, "x")?,
                y: get(cy, "y")?,
                radius: r,
            });
        }
        i = j + 1 + n;
        last = Some(Snapshot {
            disks,
            frozen: None,
            ids: cid.map(|_| ids),
        });
    }
    match last {
        Some(s) if !s.disks.is_empty() => Ok(s),
        _ => Err(Error::InvalidArgument(format!(
            "{source}: a LAMMPS dump without atoms"
        ))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn columns_with_and_without_frozen_flags_and_ids() {
        let s = parse_snapshot("# x y r\n1e-3 2e-3 4e-4\n3e-3, 4e-3, 5e-4\n", "t").unwrap();
        assert_eq!(s.disks.len(), 2);
        assert_eq!(s.disks[1].radius, 5e-4);
        assert_eq!((s.frozen, s.ids), (None, None));

        let s =
            parse_snapshot("1e-3 2e-3 4e-4 1 7\n3e-3 4e-3 5e-4 0 9 # a comment\n", "t").unwrap();
        assert_eq!(s.frozen, Some(vec![true, false]));
        assert_eq!(s.ids, Some(vec![7, 9]));
        let grains = s.grains_at_rest();
        assert_eq!((grains[1].id, grains[1].diameter), (9, 1e-3));
        assert!(grains[0].frozen && !grains[1].frozen);
    }

    #[test]
    fn malformed_lines_are_named_and_nothing_is_returned() {
        for (text, needle) in [
            ("1e-3 oops 4e-4\n", "t:1: column 2 is not a number"),
            (
                "1e-3 1e-3 4e-4 1\n1e-3 1e-3 4e-4 1 3\n",
                "t:2: every line must have",
            ),
            (
                "1e-3 1e-3 4e-4 1 -3\n",
                "t:1: id must be a non-negative integer",
            ),
            ("1e-3 1e-3 0\n", "t:1: radius must be > 0"),
            ("1e-3 inf 4e-4\n", "t:1: column 2 is not finite"),
            ("# nothing\n", "t: no disks"),
        ] {
            let e = parse_snapshot(text, "t").unwrap_err();
            assert!(e.message().contains(needle), "{text:?}: {e}");
        }
    }

    #[test]
    fn a_lammps_dump_gives_its_last_snapshot_with_ids() {
        let one = |step: u32, x: f64| {
            format!(
                "ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS pp pp pp\n\
                 0 1\n0 1\n0 1\nITEM: ATOMS id type x y z diameter\n\
                 4 1 {x} 0.002 0 0.0008\n5 1 0.003 0.004 0 0.001\n"
            )
        };
        let text = one(0, 0.001) + &one(100, 0.0015);
        let s = parse_snapshot(&text, "dump").unwrap();
        assert_eq!(s.disks[0].x, 0.0015);
        assert_eq!(s.disks[0].radius, 0.0004);
        assert_eq!(s.ids, Some(vec![4, 5]));
        let cut = &text[..text.len() - 30];
        let e = parse_snapshot(cut, "dump").unwrap_err();
        assert!(e.message().contains("dump:"), "{e}");
    }
}
