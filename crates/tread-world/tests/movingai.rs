//! Moving AI `.map` and `.scen` parsing: the shared real maps, hand-made malformed files, and
//! arbitrary input.

mod common;

use proptest::prelude::*;
use tread_world::movingai::{parse_map, parse_scen, write_map};
use tread_world::WorldError;

#[test]
#[cfg_attr(not(shared_maps), ignore = "needs the shared Moving AI maps in ../shared/data/maps, absent here")]
fn the_shared_maps_load() {
    let maps = common::shared_maps();
    for (name, g) in &maps {
        let f = g.frame();
        assert_eq!((f.width, f.height), (256, 256), "{name}");
        let blocked = g.blocked_count() as f64 / f.len() as f64;
        assert!((0.05..0.8).contains(&blocked), "{name}: {blocked}");
    }
    assert!(maps.len() >= 6, "expected the six shared maps, found {}", maps.len());
}

#[test]
#[cfg_attr(not(shared_maps), ignore = "needs the shared Moving AI maps in ../shared/data/maps, absent here")]
fn the_shared_scenarios_load_and_point_at_free_cells() {
    let dir = common::shared_dir().expect("the shared maps (cfg shared_maps is set)");
    for name in ["Boston_0_256", "Berlin_0_256"] {
        let g = tread_world::movingai::load_map(dir.join(format!("{name}.map")), 1.0).unwrap();
        let text = std::fs::read_to_string(dir.join(format!("{name}.map.scen"))).unwrap();
        let scen = parse_scen(&text, name).unwrap();
        assert!(scen.len() > 500, "{name}: {}", scen.len());
        for s in &scen {
            let (a, b) = s.cells(256);
            assert!(!g.is_blocked(a.0, a.1) && !g.is_blocked(b.0, b.1), "{name}: {s:?}");
        }
    }
}

const TINY: &str = "type octile\nheight 3\nwidth 4\nmap\n@...\n.G.S\n..TW\n";

#[test]
fn rows_flip_to_y_up_and_symbols_map_to_blocked() {
    let g = parse_map(TINY, "tiny", 0.5).unwrap();
    // file row 0 is the top row iy = 2
    assert!(g.is_blocked(0, 2) && !g.is_blocked(1, 2));
    assert!(!g.is_blocked(1, 1) && !g.is_blocked(3, 1)); // G and S passable
    assert!(g.is_blocked(2, 0) && g.is_blocked(3, 0)); // T and W blocked
    assert_eq!(g.frame().resolution_m, 0.5);
    // CRLF and a missing final newline parse the same
    let crlf = TINY.replace('\n', "\r\n");
    assert_eq!(parse_map(&crlf, "crlf", 0.5).unwrap(), g);
    assert_eq!(parse_map(TINY.trim_end(), "nolf", 0.5).unwrap(), g);
    // writing and reading back gives the same grid (G, S, T, W become . and @)
    assert_eq!(parse_map(&write_map(&g), "w", 0.5).unwrap(), g);
}

fn parse_err(text: &str) -> (usize, String) {
    match parse_map(text, "bad.map", 1.0) {
        Err(WorldError::Parse { line, message, origin }) => {
            assert_eq!(origin, "bad.map");
            (line, message)
        }
        other => panic!("expected a parse error, got {other:?}"),
    }
}

#[test]
fn malformed_maps_name_the_line_and_the_problem() {
    let (l, m) = parse_err("type octile\nheight 3\nwidth 4\nmap\n@...\n.G.\n..TW\n");
    assert_eq!(l, 6);
    assert!(m.contains("3 cells") && m.contains("width 4"), "{m}");
    let (l, m) = parse_err("type octile\nheight 3\nwidth 4\nmap\n@...\n.x..\n..TW\n");
    assert_eq!(l, 6);
    assert!(m.contains("column 2") && m.contains("'x'"), "{m}");
    let (l, m) = parse_err("type octile\nheight 3\nwidth 4\nmap\n@...\n....\n");
    assert!(m.contains("2 rows") && l >= 6, "{l} {m}");
    let (_, m) = parse_err("type octile\nheight 3\nwidth 4\n");
    assert!(m.contains("map"), "{m}");
    let (l, m) = parse_err("type octile\nheight -3\nwidth 4\nmap\n");
    assert_eq!(l, 2);
    assert!(m.contains("height"), "{m}");
    let (_, m) = parse_err("type hex\nheight 1\nwidth 1\nmap\n.\n");
    assert!(m.contains("hex"), "{m}");
    let (l, m) = parse_err("type octile\nheight 1\nwidth 2\nmap\n..\n..\n");
    assert_eq!(l, 6);
    assert!(m.contains("more than"), "{m}");
    let (l, m) = parse_err("type octile\nheight 1\nwidth 1\nmap\né\n");
    assert_eq!(l, 5);
    assert!(m.contains("cells"), "{m}");
}

#[test]
fn malformed_scenarios_name_the_line() {
    let e = parse_scen("version 1\n0\tm.map\t4\t4\t0\t0\t9\t1\t3.0\n", "s").unwrap_err();
    assert!(e.to_string().contains("s:2") && e.to_string().contains("outside"), "{e}");
    let e = parse_scen("0 m.map 4 4 0 0 1\n", "s").unwrap_err();
    assert!(e.to_string().contains("9 fields"), "{e}");
    let ok = parse_scen("version 1\n3\tm.map\t4\t4\t0\t1\t2\t3\t2.82842712\n", "s").unwrap();
    assert_eq!(ok[0].start, (0, 1));
    assert_eq!(ok[0].cells(4), ((0, 2), (2, 0)));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]
    #[test]
    fn arbitrary_text_never_panics(s in "\\PC{0,300}") {
        let _ = parse_map(&s, "fuzz", 1.0);
        let _ = parse_scen(&s, "fuzz");
    }

    #[test]
    fn arbitrary_map_like_text_never_panics(
        h in 0usize..6, w in 0usize..6,
        rows in proptest::collection::vec("[.@GSTWO\\r x]{0,7}", 0..8),
        crlf in any::<bool>(),
    ) {
        let nl = if crlf { "\r\n" } else { "\n" };
        let text = format!("type octile{nl}height {h}{nl}width {w}{nl}map{nl}{}", rows.join(nl));
        if let Ok(g) = parse_map(&text, "fuzz", 1.0) {
            prop_assert_eq!((g.frame().width, g.frame().height), (w, h));
        }
    }

    #[test]
    fn arbitrary_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..400)) {
        let text = String::from_utf8_lossy(&bytes);
        let _ = parse_map(&text, "fuzz", 1.0);
    }
}
