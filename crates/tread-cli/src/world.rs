//! `tread world`: maps, cost maps, problem sets and fields.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{bail, Context, Result};
use tread_world::{
    movingai, CollisionChecker, CostField, CostMap, FeatureTransform, MedialAxisField, MedialAxisParams, OccupancyGrid,
    ProblemSet, Terrain, TerrainKind, SHIPPED_TERRAINS,
};

/// `tread world` subcommands.
#[derive(clap::Subcommand)]
pub enum Command {
    /// Generate a city map and write it as a Moving AI `.map` file.
    City {
        /// Generator seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Width and height in cells.
        #[arg(long, default_value_t = 128)]
        size: usize,
        /// Output `.map` file.
        #[arg(long)]
        out: PathBuf,
    },
    /// Regenerate the three shipped synthetic cost maps (PGM) into a folder.
    Costmaps {
        /// Output folder.
        #[arg(long, default_value = "crates/tread-world/data/costmaps")]
        out_dir: PathBuf,
    },
    /// Write a terrain's height field as MuJoCo's height-field file (for a scene's
    /// `<hfield file="….bin">`): generated and seeded, or from a grey-scale image.
    Terrain {
        /// Generator: hills, ridge, valley or bumps (not with --from-image).
        #[arg(long, default_value = "hills", conflicts_with = "from_image")]
        kind: String,
        /// Generator seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Samples along each side (2 to 4096).
        #[arg(long, default_value_t = 129)]
        size: usize,
        /// A grey-scale PGM or PNG (black low, white high; its top row north) instead.
        #[arg(long)]
        from_image: Option<PathBuf>,
        /// Output file (`.bin`).
        #[arg(long)]
        out: PathBuf,
    },
    /// Regenerate the shipped terrain scenes' height fields into a folder.
    Terrains {
        /// Output folder.
        #[arg(long, default_value = "mjcf/scenes/terrain")]
        out_dir: PathBuf,
    },
    /// Generate a problem set: start/goal pairs for a robot on a map.
    Problems {
        /// Map: a `.map` file or `city:SEED[:SIZE]`.
        #[arg(long, default_value = "city:1")]
        map: String,
        /// Metres per cell.
        #[arg(long, default_value_t = 1.0)]
        resolution: f64,
        /// Robot (built-in name or MJCF file) whose footprint must fit.
        #[arg(long, default_value = "first-order")]
        robot: String,
        /// Number of problems.
        #[arg(long, default_value_t = 10, value_parser = clap::value_parser!(u32).range(1..=10_000))]
        n: u32,
        /// Minimum start-goal distance (m).
        #[arg(long, default_value_t = 50.0)]
        min_separation: f64,
        /// Seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Output JSON file.
        #[arg(long)]
        out: PathBuf,
    },
    /// Render a map's medial axis, local-goal field and h*, or a cost map's Theta* field, to PNG.
    Render {
        /// Obstacle map: a `.map` file or `city:SEED[:SIZE]`.
        #[arg(long, conflicts_with = "costmap")]
        map: Option<String>,
        /// Cost map: a PGM/PNG file (black easy, white impassable) or `terrain:SEED[:SIZE]`.
        #[arg(long)]
        costmap: Option<String>,
        /// Metres per cell.
        #[arg(long, default_value_t = 1.0)]
        resolution: f64,
        /// Goal "x,y" in metres (default: the roomiest cell nearest the map's centre).
        #[arg(long, allow_hyphen_values = true)]
        goal: Option<String>,
        /// Arrow spacing in cells.
        #[arg(long, default_value_t = 6, value_parser = clap::value_parser!(u32).range(1..=4096))]
        stride: u32,
        /// Longer side of the pictures in pixels.
        #[arg(long, default_value_t = 1024, value_parser = clap::value_parser!(u32).range(16..=16_384))]
        size: u32,
        /// Output folder.
        #[arg(long, default_value = "out")]
        out_dir: PathBuf,
    },
}

/// Loads `city:SEED[:SIZE]` or a `.map` file.
pub(crate) fn load_map(spec: &str, resolution: f64) -> Result<OccupancyGrid> {
    match tread::WorldSpec::parse(spec, resolution)? {
        w @ (tread::WorldSpec::Map { .. } | tread::WorldSpec::City { .. }) => Ok(tread::load_grid(&w)?.0),
        _ => bail!("--map takes a .map file or city:SEED[:SIZE], not {spec:?}"),
    }
}

/// Loads `terrain:SEED[:SIZE]`, a shipped cost map's name or a PGM/PNG file.
pub(crate) fn load_costmap(spec: &str, resolution: f64) -> Result<CostMap> {
    let w = match tread::WorldSpec::parse(spec, resolution)? {
        w @ (tread::WorldSpec::CostMap { .. } | tread::WorldSpec::Terrain { .. }) => w,
        _ => tread::WorldSpec::CostMap { path: spec.into(), resolution_m: resolution },
    };
    let (_, m) = tread::load_grid(&w)?;
    Ok(std::sync::Arc::unwrap_or_clone(m.context("a cost map")?))
}

fn parse_xy(s: &str) -> Result<(f64, f64)> {
    let v: Vec<f64> = s
        .split(',')
        .map(|t| t.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .with_context(|| format!("{s:?} is not x,y"))?;
    let [x, y] = v[..] else { bail!("{s:?} is not x,y") };
    Ok((x, y))
}

/// The free cell with the most clearance among those nearest the centre (ties: lowest index).
fn default_goal(grid: &OccupancyGrid, ft: &FeatureTransform) -> (f64, f64) {
    let f = *grid.frame();
    let (cx, cy) = (f.width as f64 / 2.0, f.height as f64 / 2.0);
    let best = (0..f.len())
        .filter(|&i| !grid.cells()[i])
        .max_by(|&a, &b| {
            let score = |i: usize| {
                let (x, y) = f.coords(i);
                ft.distance_cells(i).min(4.0) - 0.05 * ((x as f64 - cx).hypot(y as f64 - cy))
            };
            score(a).total_cmp(&score(b)).then(b.cmp(&a))
        })
        .unwrap_or(0);
    let (x, y) = f.coords(best);
    f.center(x, y)
}

fn save(canvas: &tread_pictures::Canvas, dir: &Path, name: &str) -> Result<()> {
    let path = dir.join(name);
    canvas.save(&path).with_context(|| format!("writing {}", path.display()))?;
    outln!("wrote {}", path.display());
    Ok(())
}

pub(crate) fn run(cmd: Command) -> Result<()> {
    match cmd {
        Command::City { seed, size, out } => {
            let (g, _) = tread::load_grid(&tread::WorldSpec::City { seed, size, resolution_m: 1.0 })?;
            tread::write_atomically(&out, movingai::write_map(&g).as_bytes())?;
            outln!(
                "wrote {} ({size}x{size}, {:.0}% blocked)",
                out.display(),
                100.0 * g.blocked_count() as f64 / g.frame().len() as f64
            );
        }
        Command::Costmaps { out_dir } => {
            std::fs::create_dir_all(&out_dir).with_context(|| format!("creating {}", out_dir.display()))?;
            for seed in 1..=3 {
                let m = CostMap::shipped(seed);
                let path = out_dir.join(format!("terrain_{seed}.pgm"));
                m.save_pgm(&path)?;
                outln!("wrote {}", path.display());
            }
        }
        Command::Terrain { kind, seed, size, from_image, out } => {
            let t = match from_image {
                Some(path) => {
                    let bytes = std::fs::read(&path).with_context(|| format!("reading {}", path.display()))?;
                    Terrain::from_image_bytes(&bytes, &path.display().to_string())?
                }
                None => Terrain::generate(TerrainKind::from_name(&kind)?, size, size, seed)?,
            };
            tread::write_atomically(&out, &t.to_mujoco_hfield())?;
            outln!("wrote {} ({} x {} samples)", out.display(), t.nrow(), t.ncol());
        }
        Command::Terrains { out_dir } => {
            std::fs::create_dir_all(&out_dir).with_context(|| format!("creating {}", out_dir.display()))?;
            for (file, kind, seed, size) in SHIPPED_TERRAINS {
                let path = out_dir.join(file);
                tread::write_atomically(&path, &Terrain::generate(kind, size, size, seed)?.to_mujoco_hfield())?;
                outln!("wrote {} ({} seed {seed}, {size} x {size})", path.display(), kind.name());
            }
        }
        Command::Problems { map, resolution, robot, n, min_separation, seed, out } => {
            let grid = load_map(&map, resolution)?;
            let robot = crate::resolve_robot(&robot)?;
            let fp = robot.system.footprint();
            let checker = CollisionChecker::new(grid, fp)
                .with_safety_margin(robot.safety_margin_m)
                .map_err(anyhow::Error::msg)?;
            let set = ProblemSet::generate(&checker, &map, n as usize, min_separation, fp.bounding_radius(), seed)?;
            set.save(&out)?;
            outln!("wrote {} problems to {}", set.problems.len(), out.display());
        }
        Command::Render { map, costmap, resolution, goal, stride, size, out_dir } => {
            std::fs::create_dir_all(&out_dir).with_context(|| format!("creating {}", out_dir.display()))?;
            match (map, costmap) {
                (Some(spec), None) => {
                    let grid = load_map(&spec, resolution)?;
                    let ft = FeatureTransform::of_obstacles(&grid);
                    let goal = match goal {
                        Some(g) => parse_xy(&g)?,
                        None => default_goal(&grid, &ft),
                    };
                    let t = Instant::now();
                    let field = MedialAxisField::with_clearance(&grid, &ft, goal, MedialAxisParams::default())?;
                    outln!(
                        "medial-axis field for goal {:.1},{:.1} in {:.1} ms ({} reachable cells, {:.1}% fallback)",
                        goal.0,
                        goal.1,
                        t.elapsed().as_secs_f64() * 1e3,
                        field.reachable_cells(),
                        100.0 * field.fallback_fraction()
                    );
                    save(
                        &tread_pictures::medial_axis_picture(&grid, &field, stride as usize, size),
                        &out_dir,
                        "medial_axis.png",
                    )?;
                    save(&tread_pictures::h_star_picture(&grid, &field, size), &out_dir, "h_star.png")?;
                }
                (None, Some(spec)) => {
                    let map = load_costmap(&spec, resolution)?;
                    let (w, h) = map.frame().extent_m();
                    let goal = match goal {
                        Some(g) => parse_xy(&g)?,
                        None => (0.5 * w, 0.5 * h),
                    };
                    let t = Instant::now();
                    let field = CostField::on_cost_map(&map, goal, tread_world::DEFAULT_K)?;
                    outln!(
                        "Theta* cost field for goal {:.1},{:.1} in {:.1} ms",
                        goal.0,
                        goal.1,
                        t.elapsed().as_secs_f64() * 1e3
                    );
                    save(
                        &tread_pictures::cost_map_picture(&map, Some(&field), stride as usize, size),
                        &out_dir,
                        "cost_map.png",
                    )?;
                }
                _ => bail!("give --map or --costmap"),
            }
        }
    }
    Ok(())
}
