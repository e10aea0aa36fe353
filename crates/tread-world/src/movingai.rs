//! Moving AI benchmark files: `.map` grids and `.scen` scenarios (N. Sturtevant, 2012).
//!
//! `.map`: a header (`type octile`, `height H`, `width W`, in any order), the line `map`, then H
//! rows of W characters. `.`, `G` and `S` are passable; `@`, `O`, `T` and `W` (water) are blocked
//! for a ground vehicle. CRLF or LF line ends; the last line break is optional.
//!
//! tread parses these itself instead of using the `movingai` crate. It needs errors that name the
//! line and column, and arbitrary bytes must never make it panic (there is a property test).

use std::path::Path;

use crate::error::WorldError;
use crate::grid::{GridFrame, OccupancyGrid};

/// Parses a `.map` file's text. Row 0 of the file is the grid's top row.
///
/// # Errors
/// [`WorldError::Parse`] naming the line and what is wrong.
pub fn parse_map(text: &str, origin: &str, resolution_m: f64) -> Result<OccupancyGrid, WorldError> {
    let err = |line: usize, message: String| WorldError::Parse { origin: origin.to_owned(), line, message };
    let mut lines = text.split('\n').map(|l| l.strip_suffix('\r').unwrap_or(l)).enumerate();
    let (mut width, mut height, mut kind) = (None, None, None);
    let map_line = loop {
        let Some((i, line)) = lines.next() else {
            return Err(err(text.lines().count().max(1), "missing the `map` line that starts the grid".into()));
        };
        let n = i + 1;
        let line = line.trim();
        if line.is_empty() {
            continue;
        }
        if line == "map" {
            break n;
        }
        let (key, value) = line
            .split_once(char::is_whitespace)
            .ok_or_else(|| err(n, format!("expected `key value` in the header, got {line:?}")))?;
        let value = value.trim();
        let number = |v: &str| -> Result<usize, WorldError> {
            match v.parse::<usize>() {
                Ok(x) if x > 0 && x <= crate::MAX_SIDE_CELLS => Ok(x),
                _ => Err(err(n, format!("{key} must be a whole number in 1..={}, got {v:?}", crate::MAX_SIDE_CELLS))),
            }
        };
        match key {
            "type" => kind = Some(value.to_owned()),
            "height" => height = Some(number(value)?),
            "width" => width = Some(number(value)?),
            other => return Err(err(n, format!("unknown header key {other:?}"))),
        }
    };
    if let Some(k) = &kind {
        if k != "octile" {
            return Err(err(1, format!("map type {k:?} is not supported (only octile)")));
        }
    }
    let width = width.ok_or_else(|| err(map_line, "header has no width".into()))?;
    let height = height.ok_or_else(|| err(map_line, "header has no height".into()))?;
    if width * height > crate::MAX_CELLS {
        return Err(err(
            map_line,
            format!("a map may have at most {} cells; this one would need {}", crate::MAX_CELLS, width * height),
        ));
    }
    if !(resolution_m > 0.0 && resolution_m.is_finite()) {
        return Err(WorldError::Invalid(format!("resolution {resolution_m} m per cell must be positive")));
    }
    let frame = GridFrame { width, height, resolution_m };
    let mut blocked = vec![false; frame.len()];
    let mut rest: Vec<(usize, &str)> = lines.collect();
    while rest.last().is_some_and(|(_, l)| l.trim().is_empty()) {
        rest.pop(); // trailing line breaks
    }
    let mut rows = 0;
    for (i, line) in rest {
        let n = i + 1;
        if rows == height {
            if line.trim().is_empty() {
                continue;
            }
            return Err(err(n, format!("more than the {height} rows the header announces")));
        }
        let bytes = line.as_bytes();
        if bytes.len() != width {
            return Err(err(
                n,
                format!("row {rows} has {} cells, the header says width {width}", line.chars().count()),
            ));
        }
        let iy = height - 1 - rows;
        for (ix, &c) in bytes.iter().enumerate() {
            blocked[frame.index(ix, iy)] = match c {
                b'.' | b'G' | b'S' => false,
                b'@' | b'O' | b'T' | b'W' => true,
                _ => {
                    let ch = line[ix..].chars().next().unwrap_or('?');
                    return Err(err(n, format!("column {}: unknown terrain {ch:?}", ix + 1)));
                }
            };
        }
        rows += 1;
    }
    if rows != height {
        return Err(err(map_line + rows + 1, format!("{rows} rows, the header says height {height}")));
    }
    Ok(OccupancyGrid::new(frame, blocked))
}

/// Reads a `.map` file.
///
/// # Errors
/// [`WorldError::Io`] or [`WorldError::Parse`].
pub fn load_map(path: impl AsRef<Path>, resolution_m: f64) -> Result<OccupancyGrid, WorldError> {
    let path = path.as_ref();
    let bytes = std::fs::read(path).map_err(|e| WorldError::io(path, e))?;
    let text = String::from_utf8(bytes).map_err(|e| WorldError::Parse {
        origin: path.display().to_string(),
        line: 1 + e.as_bytes()[..e.utf8_error().valid_up_to()].iter().filter(|&&b| b == b'\n').count(),
        message: "not UTF-8 text".into(),
    })?;
    parse_map(&text, &path.display().to_string(), resolution_m)
}

/// The `.map` text of a grid (`@` blocked, `.` free, LF line ends).
pub fn write_map(grid: &OccupancyGrid) -> String {
    let f = grid.frame();
    let mut s = format!("type octile\nheight {}\nwidth {}\nmap\n", f.height, f.width);
    for row in 0..f.height {
        let iy = f.height - 1 - row;
        s.extend((0..f.width).map(|ix| if grid.is_blocked(ix, iy) { '@' } else { '.' }));
        s.push('\n');
    }
    s
}

/// One `.scen` row: a start and a goal cell in the file's coordinates (x = column, y = row from
/// the top) and the optimal octile path length.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// Difficulty bucket.
    pub bucket: u32,
    /// Map file name the scenario refers to.
    pub map: String,
    /// Start column and row.
    pub start: (usize, usize),
    /// Goal column and row.
    pub goal: (usize, usize),
    /// Optimal 8-connected path length in cells.
    pub optimal_length: f64,
}

impl Scenario {
    /// Start and goal as grid cells `(ix, iy)` for a map `height` rows tall.
    pub fn cells(&self, height: usize) -> ((usize, usize), (usize, usize)) {
        let flip = |(x, y): (usize, usize)| (x, height.saturating_sub(1 + y));
        (flip(self.start), flip(self.goal))
    }
}

/// Parses a `.scen` file (tab- or space-separated; the `version` line is optional).
///
/// # Errors
/// [`WorldError::Parse`] naming the line.
pub fn parse_scen(text: &str, origin: &str) -> Result<Vec<Scenario>, WorldError> {
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let n = i + 1;
        let line = line.trim();
        if line.is_empty() || (n == 1 && line.starts_with("version")) {
            continue;
        }
        let f: Vec<&str> = line.split_whitespace().collect();
        let err = |m: String| WorldError::Parse { origin: origin.to_owned(), line: n, message: m };
        if f.len() != 9 {
            return Err(err(format!("expected 9 fields, found {}", f.len())));
        }
        let int = |k: usize| {
            f[k].parse::<usize>().map_err(|_| err(format!("field {} {:?} is not a whole number", k + 1, f[k])))
        };
        let (w, h) = (int(2)?, int(3)?);
        let (sx, sy, gx, gy) = (int(4)?, int(5)?, int(6)?, int(7)?);
        if sx >= w || gx >= w || sy >= h || gy >= h {
            return Err(err(format!("start or goal outside the {w}x{h} map")));
        }
        out.push(Scenario {
            bucket: int(0)? as u32,
            map: f[1].to_owned(),
            start: (sx, sy),
            goal: (gx, gy),
            optimal_length: f[8].parse().map_err(|_| err(format!("optimal length {:?} is not a number", f[8])))?,
        });
    }
    Ok(out)
}
