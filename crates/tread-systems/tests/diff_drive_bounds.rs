//! `System::min_secs_to_travel` against propagation: full throttle straight ahead, the fastest
//! way to cover a distance, never beats the bound and (from a forward speed) meets it within a
//! step.

use tread_core::{Plan, Trajectory};
use tread_systems::builtin;

#[test]
fn the_second_order_drive_covers_no_distance_sooner_than_its_bound_and_full_throttle_meets_it() {
    let r = builtin::robot("second-order").unwrap().unwrap();
    let sys = &*r.system;
    let (hi, dt, limit) = (sys.control_bounds().hi().to_vec(), sys.step_secs(), sys.max_speed_mps());
    let mut p = sys.propagator();
    let (mut step, mut one) = (Plan::new(2), Trajectory::new(5, dt));
    for v0 in [0.0, 0.35, 0.7, -0.3] {
        let start = [0.0, 0.0, 0.0, v0, v0];
        let mut s = start.to_vec();
        let mut t = 0.0;
        let mut checked = 0;
        for _ in 0..600 {
            // full throttle, held inside the speed limit as the planner's saturation holds it
            let a: Vec<f64> = (0..2).map(|i| hi[i].min((limit * (1.0 - 1e-9) - s[3 + i]) / dt)).collect();
            step.clear();
            step.push(&a, 1);
            p.propagate(&s, &step, &mut one).unwrap();
            let prev_x = s[0];
            s = one.last().unwrap().to_vec();
            t += dt;
            for d in [0.5, 1.0, 5.0, 30.0] {
                if s[0] >= d && prev_x < d {
                    checked += 1;
                    let bound = sys.min_secs_to_travel(&start, d);
                    assert!(bound <= t + 1e-9, "v0 {v0}, {d} m: bound {bound} s, full throttle {t} s");
                    // a backward start must stop first, which the bound does not count
                    if v0 >= 0.0 {
                        assert!(bound > t - 2.0 * dt, "v0 {v0}, {d} m: bound {bound} s, full throttle {t} s");
                    }
                }
            }
        }
        assert_eq!(checked, 4, "v0 {v0}: every distance was passed");
    }
    // from rest, a long way: the straight-line time plus v_max / (2 a) = 0.7 / 0.4 = 1.75 s
    let long = sys.min_secs_to_travel(&[0.0; 5], 100.0);
    assert!((long - (100.0 / 0.7 + 1.75)).abs() < 1e-9, "{long}");
    // the first-order drive has no acceleration limit: the plain bound
    let f = builtin::robot("first-order").unwrap().unwrap();
    let v = f.system.max_speed_mps();
    assert_eq!(f.system.min_secs_to_travel(&[0.0; 3], 7.0), 7.0 / v);
}
