//! Grid traversal along a segment (Amanatides & Woo): every cell the segment passes through.

use crate::grid::GridFrame;

/// Calls `visit(ix, iy, t0, t1)` for every cell the segment from `a` to `b` (world metres)
/// passes through, in order, where `[t0, t1] ⊂ [0, 1]` is the part of the segment inside that
/// cell; stops at the first `false`. Returns whether all visits returned true; a segment that
/// starts or ends outside the grid returns false.
pub(crate) fn traverse_t(
    frame: &GridFrame,
    a: (f64, f64),
    b: (f64, f64),
    mut visit: impl FnMut(usize, usize, f64, f64) -> bool,
) -> bool {
    let res = frame.resolution_m;
    let (Some((mut ix, mut iy)), Some((ex, ey))) = (frame.cell_of(a.0, a.1), frame.cell_of(b.0, b.1)) else {
        return false;
    };
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let step_x: i64 = if dx > 0.0 { 1 } else { -1 };
    let step_y: i64 = if dy > 0.0 { 1 } else { -1 };
    let t_delta_x = if dx != 0.0 { res / dx.abs() } else { f64::INFINITY };
    let t_delta_y = if dy != 0.0 { res / dy.abs() } else { f64::INFINITY };
    let next_boundary = |i: usize, step: i64| if step > 0 { (i + 1) as f64 * res } else { i as f64 * res };
    let mut t_max_x = if dx != 0.0 { (next_boundary(ix, step_x) - a.0) / dx } else { f64::INFINITY };
    let mut t_max_y = if dy != 0.0 { (next_boundary(iy, step_y) - a.1) / dy } else { f64::INFINITY };
    let mut t = 0.0;
    for _ in 0..frame.width + frame.height + 2 {
        let t_exit = t_max_x.min(t_max_y).min(1.0);
        if (ix == ex && iy == ey) || t_exit >= 1.0 {
            // the end cell (or, numerically, its neighbour holding the end point)
            return visit(ix, iy, t, 1.0) && (ix == ex && iy == ey || visit(ex, ey, 1.0, 1.0));
        }
        if !visit(ix, iy, t, t_exit) {
            return false;
        }
        t = t_exit;
        if t_max_x.is_finite() && (t_max_x - t_max_y).abs() <= 1e-12 * t_max_x.abs().max(1.0) {
            // Through a corner: the segment touches both side cells there. Visit them (with an
            // empty interval) so a line of sight never slips between two diagonal obstacles.
            let nx = ix as i64 + step_x;
            let ny = iy as i64 + step_y;
            if nx < 0 || ny < 0 || nx as usize >= frame.width || ny as usize >= frame.height {
                return false;
            }
            if !visit(nx as usize, iy, t, t) || !visit(ix, ny as usize, t, t) {
                return false;
            }
            ix = nx as usize;
            iy = ny as usize;
            t_max_x += t_delta_x;
            t_max_y += t_delta_y;
            continue;
        }
        if t_max_x < t_max_y {
            let nx = ix as i64 + step_x;
            if nx < 0 || nx as usize >= frame.width {
                return false;
            }
            ix = nx as usize;
            t_max_x += t_delta_x;
        } else {
            let ny = iy as i64 + step_y;
            if ny < 0 || ny as usize >= frame.height {
                return false;
            }
            iy = ny as usize;
            t_max_y += t_delta_y;
        }
    }
    false
}

/// [`traverse_t`] without the intervals.
pub(crate) fn traverse(
    frame: &GridFrame,
    a: (f64, f64),
    b: (f64, f64),
    mut visit: impl FnMut(usize, usize) -> bool,
) -> bool {
    traverse_t(frame, a, b, |x, y, _, _| visit(x, y))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cells(a: (f64, f64), b: (f64, f64)) -> Vec<(usize, usize)> {
        let f = GridFrame { width: 10, height: 10, resolution_m: 1.0 };
        let mut v = Vec::new();
        assert!(traverse(&f, a, b, |x, y| {
            v.push((x, y));
            true
        }));
        v
    }

    #[test]
    fn horizontal_diagonal_and_shallow_lines() {
        assert_eq!(cells((0.5, 0.5), (3.5, 0.5)), vec![(0, 0), (1, 0), (2, 0), (3, 0)]);
        assert_eq!(cells((3.5, 2.5), (1.5, 2.5)), vec![(3, 2), (2, 2), (1, 2)]);
        let d = cells((0.2, 0.1), (2.9, 1.2));
        assert_eq!(d.first(), Some(&(0, 0)));
        assert_eq!(d.last(), Some(&(2, 1)));
        // consecutive cells share an edge (the traversal is 4-connected, nothing skipped), except
        // through an exact corner, where both side cells are visited before the diagonal one
        assert_eq!(cells((0.5, 0.5), (2.5, 2.5)), vec![(0, 0), (1, 0), (0, 1), (1, 1), (2, 1), (1, 2), (2, 2)]);
        for w in d.windows(2) {
            let (a, b) = (w[0], w[1]);
            assert_eq!((a.0 as i64 - b.0 as i64).abs() + (a.1 as i64 - b.1 as i64).abs(), 1);
        }
        assert_eq!(cells((1.5, 1.5), (1.5, 1.5)), vec![(1, 1)]);
    }

    #[test]
    fn intervals_cover_the_segment_once() {
        let f = GridFrame { width: 10, height: 10, resolution_m: 0.5 };
        let mut total = 0.0;
        let mut last = 0.0;
        assert!(traverse_t(&f, (0.3, 4.7), (4.1, 0.2), |_, _, t0, t1| {
            assert!((t0 - last).abs() < 1e-12 && t1 >= t0);
            last = t1;
            total += t1 - t0;
            true
        }));
        assert!((total - 1.0).abs() < 1e-12);
    }
}

#[cfg(test)]
mod axis_tests {
    use super::*;

    #[test]
    fn vertical_and_horizontal_lines_do_not_step_sideways() {
        let f = GridFrame { width: 10, height: 10, resolution_m: 1.0 };
        for (a, b) in [((3.5, 1.5), (3.5, 8.5)), ((3.5, 8.5), (3.5, 1.5)), ((1.5, 3.5), (8.5, 3.5))] {
            let mut v = Vec::new();
            assert!(traverse(&f, a, b, |x, y| {
                v.push((x, y));
                true
            }));
            assert_eq!(v.len(), 8, "{a:?} -> {b:?}: {v:?}");
            assert!(v.iter().all(|c| c.0 == v[0].0) || v.iter().all(|c| c.1 == v[0].1), "{v:?}");
        }
    }
}
