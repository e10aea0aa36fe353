//! [`Model`]: a compiled, immutable MuJoCo model.

use std::ffi::{CStr, CString};
use std::mem::MaybeUninit;
use std::os::raw::c_char;
use std::path::Path;
use std::ptr::NonNull;
use std::sync::Mutex;

use crate::error::MujocoError;
use crate::ffi;
use crate::state::StateLayout;
use crate::sys;

/// MuJoCo's compiler swaps the process-wide error handlers while it runs, so models are compiled
/// one at a time.
static LOAD_LOCK: Mutex<()> = Mutex::new(());

/// Name of the in-memory file used to compile a model given as a string.
const VFS_FILE: &str = "tread_model.xml";

/// Kinds of named MuJoCo objects that [`Model::id`] and [`Model::name`] look up.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ObjectKind {
    /// `<body>`.
    Body,
    /// `<joint>` (and `<freejoint>`).
    Joint,
    /// `<geom>`.
    Geom,
    /// `<site>`.
    Site,
    /// `<actuator>` children.
    Actuator,
    /// `<tendon>` children.
    Tendon,
    /// `<custom><numeric>`.
    Numeric,
    /// `<custom><text>`.
    Text,
}

impl ObjectKind {
    fn raw(self) -> i32 {
        (match self {
            ObjectKind::Body => sys::mjOBJ_BODY,
            ObjectKind::Joint => sys::mjOBJ_JOINT,
            ObjectKind::Geom => sys::mjOBJ_GEOM,
            ObjectKind::Site => sys::mjOBJ_SITE,
            ObjectKind::Actuator => sys::mjOBJ_ACTUATOR,
            ObjectKind::Tendon => sys::mjOBJ_TENDON,
            ObjectKind::Numeric => sys::mjOBJ_NUMERIC,
            ObjectKind::Text => sys::mjOBJ_TEXT,
        }) as i32
    }
}

/// Geometric primitive of a geom (`mjtGeom`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GeomKind {
    /// Infinite plane (the floor).
    Plane,
    /// Height field.
    HeightField,
    /// Sphere; size\[0\] = radius.
    Sphere,
    /// Capsule; size\[0\] = radius, size\[1\] = half-length along local z.
    Capsule,
    /// Ellipsoid; size = the three radii.
    Ellipsoid,
    /// Cylinder; size\[0\] = radius, size\[1\] = half-length along local z.
    Cylinder,
    /// Box; size = the three half-sizes.
    Box,
    /// Mesh.
    Mesh,
    /// A type this wrapper does not know.
    Other(i32),
}

/// A height field's elevation grid, borrowed from the model (`hfield_*`): `nrow` rows of `ncol`
/// samples, row-major, row 0 at local y = -`half_x_y[1]`, column 0 at local x = -`half_x_y[0]`.
/// A sample `s` (in [0, 1]) stands `s * top` above the geom's frame.
#[derive(Debug, Clone, Copy)]
pub struct HeightField<'a> {
    /// Rows (along local y).
    pub nrow: usize,
    /// Columns (along local x).
    pub ncol: usize,
    /// Half extents in local x and y (m).
    pub half_x_y: [f64; 2],
    /// Elevation of a sample of 1 (m).
    pub top: f64,
    /// Depth of the base below the frame (m; MuJoCo's `size[3]`).
    pub base: f64,
    /// The samples, `nrow * ncol`, each in [0, 1].
    pub data: &'a [f32],
}

impl HeightField<'_> {
    /// The height (m, in the geom's frame) at local (x, y), bilinear between the four samples of
    /// its cell; `None` outside the field. MuJoCo collides with two triangles per cell instead:
    /// the two agree at the samples and on the cell's edges, and inside a cell differ by at most a
    /// quarter of its twist (|h00 + h11 - h01 - h10| / 4).
    pub fn height_at(&self, x: f64, y: f64) -> Option<f64> {
        let [hx, hy] = self.half_x_y;
        if !(x.abs() <= hx && y.abs() <= hy) || self.nrow < 2 || self.ncol < 2 {
            return None;
        }
        let fc = (x + hx) / (2.0 * hx) * (self.ncol - 1) as f64;
        let fr = (y + hy) / (2.0 * hy) * (self.nrow - 1) as f64;
        let (c0, r0) = ((fc.floor() as usize).min(self.ncol - 2), (fr.floor() as usize).min(self.nrow - 2));
        let (tc, tr) = (fc - c0 as f64, fr - r0 as f64);
        let at = |r: usize, c: usize| f64::from(self.data[r * self.ncol + c]);
        let low = at(r0, c0) * (1.0 - tc) + at(r0, c0 + 1) * tc;
        let high = at(r0 + 1, c0) * (1.0 - tc) + at(r0 + 1, c0 + 1) * tc;
        Some((low * (1.0 - tr) + high * tr) * self.top)
    }
}

/// Kind of a joint (`mjtJoint`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    /// Free joint: 3 positions and a unit quaternion in qpos, 6 DOFs (linear, then angular).
    Free,
    /// Ball joint: a unit quaternion, 3 DOFs.
    Ball,
    /// Slide (prismatic) joint along its axis.
    Slide,
    /// Hinge (revolute) joint about its axis.
    Hinge,
    /// A type this wrapper does not know.
    Other(i32),
}

/// A compiled MuJoCo model (`mjModel`). Immutable once loaded, hence `Send + Sync`: share it in an
/// [`std::sync::Arc`] between threads, each with its own [`crate::Data`].
pub struct Model {
    ptr: NonNull<sys::mjModel>,
    origin: String,
}

// SAFETY: the wrapper never mutates an mjModel after compilation, and MuJoCo only reads the model
// while stepping (mj_step takes `const mjModel*`), so sharing and sending it is sound.
unsafe impl Send for Model {}
// SAFETY: see the `Send` impl: all access through `&Model` is read-only.
unsafe impl Sync for Model {}

impl std::fmt::Debug for Model {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Model")
            .field("origin", &self.origin)
            .field("nq", &self.nq())
            .field("nv", &self.nv())
            .field("nu", &self.nu())
            .finish()
    }
}

impl Drop for Model {
    fn drop(&mut self) {
        // SAFETY: ptr came from mj_loadXML, is non-null and is freed only here.
        unsafe { sys::mj_deleteModel(self.ptr.as_ptr()) }
    }
}

fn check_version() -> Result<(), MujocoError> {
    let library = crate::library_version();
    let header = sys::mjVERSION_HEADER as i32;
    if library != header {
        return Err(MujocoError::VersionMismatch { header, library });
    }
    Ok(())
}

impl Model {
    /// Loads and compiles an MJCF file. Includes and assets resolve relative to its folder.
    ///
    /// # Errors
    /// [`MujocoError::Load`] with MuJoCo's message if the file is missing or does not compile.
    pub fn from_xml_file(path: impl AsRef<Path>) -> Result<Model, MujocoError> {
        let path = path.as_ref();
        let origin = path.display().to_string();
        if !path.is_file() {
            return Err(MujocoError::Io { path: origin, message: "no such file".into() });
        }
        let cpath = CString::new(path.to_string_lossy().as_bytes()).map_err(|_| MujocoError::Nul(origin.clone()))?;
        Self::load(origin, |err, len| {
            // SAFETY: cpath is a valid C string, a null VFS makes MuJoCo read from disk, and the
            // error buffer is valid for `len` bytes.
            unsafe { sys::mj_loadXML(cpath.as_ptr(), std::ptr::null(), err, len) }
        })
    }

    /// Compiles an MJCF document held in memory. It cannot `<include>` other files; their paths
    /// would not resolve (see [`Model::from_xml_files`]).
    ///
    /// # Errors
    /// [`MujocoError::Load`] with MuJoCo's message if it does not compile.
    pub fn from_xml_str(xml: &str) -> Result<Model, MujocoError> {
        Self::from_xml_files(VFS_FILE, &[(VFS_FILE, xml)])
    }

    /// Compiles an MJCF document held in memory together with the files it `<include>`s or loads
    /// (height fields, textures), all given as `(file name, bytes)` in an in-memory file system
    /// (MuJoCo's VFS). `main` names the document to compile. MuJoCo's VFS matches file names
    /// without their folders, so an `<include file="../robot.xml"/>` finds the file given as
    /// `robot.xml`.
    ///
    /// # Errors
    /// [`MujocoError::Load`] if `main` is not among `files`, a file is too large or its name too
    /// long for the VFS, or the model does not compile (with MuJoCo's message).
    pub fn from_xml_files<T: AsRef<[u8]>>(main: &str, files: &[(&str, T)]) -> Result<Model, MujocoError> {
        let origin = if main == VFS_FILE { "<string>".to_owned() } else { format!("<embedded {main}>") };
        let load_error = |message: String| MujocoError::Load { origin: origin.clone(), message };
        if !files.iter().any(|(n, _)| *n == main) {
            return Err(load_error(format!("{main:?} is not among the in-memory files")));
        }
        if files.len() > sys::mjMAXVFS as usize {
            return Err(load_error(format!("{} files; MuJoCo's VFS holds at most {}", files.len(), sys::mjMAXVFS)));
        }
        // The VFS is about 2 MB (2000 file names of 1000 bytes): keep it off the stack.
        let mut vfs: Box<MaybeUninit<sys::mjVFS>> = Box::new_uninit();
        // SAFETY: mj_defaultVFS initialises every field of the struct it is given.
        unsafe { sys::mj_defaultVFS(vfs.as_mut_ptr()) };
        // SAFETY: initialised just above.
        let mut vfs: Box<sys::mjVFS> = unsafe { vfs.assume_init() };
        let mut result = Ok(());
        for (name, text) in files {
            let text = text.as_ref();
            let added = (|| {
                let len = i32::try_from(text.len()).map_err(|_| format!("{name}: larger than 2 GiB"))?;
                if name.len() >= sys::mjMAXVFSNAME as usize {
                    return Err(format!("{name}: file name longer than {} bytes", sys::mjMAXVFSNAME - 1));
                }
                let cname = CString::new(*name).map_err(|_| format!("{name:?}: file name holds a NUL"))?;
                // SAFETY: vfs is initialised, cname is a valid C string.
                let rc = unsafe { sys::mj_makeEmptyFileVFS(&mut *vfs, cname.as_ptr(), len) };
                if rc != 0 {
                    return Err(format!("{name}: could not create the in-memory file (code {rc})"));
                }
                // SAFETY: mj_makeEmptyFileVFS allocated `len` bytes at filedata[idx] for this file.
                unsafe {
                    let idx = sys::mj_findFileVFS(&*vfs, cname.as_ptr());
                    debug_assert!(idx >= 0);
                    std::ptr::copy_nonoverlapping(text.as_ptr(), vfs.filedata[idx as usize] as *mut u8, text.len());
                }
                Ok(())
            })();
            if let Err(e) = added {
                result = Err(load_error(e));
                break;
            }
        }
        let result = result.and_then(|()| {
            let cmain = CString::new(main).map_err(|_| load_error(format!("{main:?}: file name holds a NUL")))?;
            Self::load(origin.clone(), |err, elen| {
                // SAFETY: the VFS holds the files; the error buffer is valid for `elen` bytes.
                unsafe { sys::mj_loadXML(cmain.as_ptr(), &*vfs, err, elen) }
            })
        });
        // SAFETY: frees the buffers mj_makeEmptyFileVFS allocated; the box itself drops after.
        unsafe { sys::mj_deleteVFS(&mut *vfs) };
        result
    }

    fn load(origin: String, load: impl FnOnce(*mut c_char, i32) -> *mut sys::mjModel) -> Result<Model, MujocoError> {
        check_version()?;
        ffi::install_handlers();
        let mut err = [0 as c_char; 1024];
        let ptr = {
            let _guard = LOAD_LOCK.lock().unwrap_or_else(|p| p.into_inner());
            load(err.as_mut_ptr(), err.len() as i32)
        };
        ffi::log_pending_warnings("compiling the model");
        match NonNull::new(ptr) {
            Some(ptr) => Ok(Model { ptr, origin }),
            None => {
                // SAFETY: MuJoCo NUL-terminates the error buffer it was given.
                let message = unsafe { CStr::from_ptr(err.as_ptr()) }.to_string_lossy().trim().to_owned();
                Err(MujocoError::Load { origin, message })
            }
        }
    }

    /// Where the model came from: its path, or `<string>`.
    pub fn origin(&self) -> &str {
        &self.origin
    }

    /// The model's name (`<mujoco model="...">`), empty if unnamed.
    pub fn model_name(&self) -> &str {
        // SAFETY: m->names starts with the model's NUL-terminated name and lives as long as self.
        unsafe { CStr::from_ptr(self.raw().names) }.to_str().unwrap_or("")
    }

    /// The raw model, for fields this wrapper does not expose. Reading through its pointers is
    /// `unsafe`.
    pub fn raw(&self) -> &sys::mjModel {
        // SAFETY: ptr is valid for the life of self and never mutated.
        unsafe { self.ptr.as_ref() }
    }

    /// Pointer for FFI calls. MuJoCo functions taking it must not write to it.
    pub fn as_ptr(&self) -> *const sys::mjModel {
        self.ptr.as_ptr()
    }

    /// Number of generalised coordinates.
    pub fn nq(&self) -> usize {
        self.raw().nq as usize
    }
    /// Number of degrees of freedom.
    pub fn nv(&self) -> usize {
        self.raw().nv as usize
    }
    /// Number of actuator activations.
    pub fn na(&self) -> usize {
        self.raw().na as usize
    }
    /// Number of actuators (controls).
    pub fn nu(&self) -> usize {
        self.raw().nu as usize
    }
    /// Number of bodies, the world body 0 included.
    pub fn nbody(&self) -> usize {
        self.raw().nbody as usize
    }
    /// Number of joints.
    pub fn njnt(&self) -> usize {
        self.raw().njnt as usize
    }
    /// Number of geoms.
    pub fn ngeom(&self) -> usize {
        self.raw().ngeom as usize
    }
    /// Simulation timestep in seconds (`<option timestep>`).
    pub fn timestep_secs(&self) -> f64 {
        self.raw().opt.timestep
    }
    /// Number of `mjtNum`s in the mjData stack (`<size nstack>`), the arena `mj_copyData` copies.
    pub fn nstack(&self) -> usize {
        self.raw().nstack as usize
    }

    /// The layout of this model's state snapshot.
    pub fn state_layout(&self) -> StateLayout {
        StateLayout::new(self.nq(), self.nv(), self.na(), self.nu())
    }

    /// Id of the named object, if it exists.
    pub fn id(&self, kind: ObjectKind, name: &str) -> Option<usize> {
        let cname = CString::new(name).ok()?;
        // SAFETY: model valid, cname a valid C string.
        let id = unsafe { sys::mj_name2id(self.as_ptr(), kind.raw(), cname.as_ptr()) };
        usize::try_from(id).ok()
    }

    /// Name of an object, if it has one.
    pub fn name(&self, kind: ObjectKind, id: usize) -> Option<&str> {
        // SAFETY: model valid; mj_id2name returns null or a pointer into m->names, which lives
        // as long as the model.
        let p = unsafe { sys::mj_id2name(self.as_ptr(), kind.raw(), id as i32) };
        if p.is_null() {
            return None;
        }
        // SAFETY: non-null, NUL-terminated, owned by the model.
        unsafe { CStr::from_ptr(p) }.to_str().ok().filter(|s| !s.is_empty())
    }

    /// The numbers of a `<custom><numeric name=... data=...>` field.
    pub fn numeric(&self, name: &str) -> Option<&[f64]> {
        let id = self.id(ObjectKind::Numeric, name)?;
        let m = self.raw();
        // SAFETY: id < nnumeric; numeric_adr/size index into numeric_data (nnumericdata long).
        unsafe {
            let adr = *m.numeric_adr.add(id) as usize;
            let size = *m.numeric_size.add(id) as usize;
            Some(std::slice::from_raw_parts(m.numeric_data.add(adr), size))
        }
    }

    /// The string of a `<custom><text name=... data=...>` field.
    pub fn text(&self, name: &str) -> Option<&str> {
        let id = self.id(ObjectKind::Text, name)?;
        let m = self.raw();
        // SAFETY: id < ntext; text_adr points at a NUL-terminated string inside text_data.
        let s = unsafe { CStr::from_ptr(m.text_data.add(*m.text_adr.add(id) as usize)) };
        s.to_str().ok()
    }

    /// Control range `(lo, hi)` of actuator `i`, or `None` if the actuator is not `ctrllimited`.
    pub fn actuator_ctrlrange(&self, i: usize) -> Option<(f64, f64)> {
        assert!(i < self.nu(), "actuator {i} out of range");
        let m = self.raw();
        // SAFETY: i < nu; ctrllimited has nu entries, ctrlrange 2*nu.
        unsafe {
            if *m.actuator_ctrllimited.add(i) == 0 {
                return None;
            }
            Some((*m.actuator_ctrlrange.add(2 * i), *m.actuator_ctrlrange.add(2 * i + 1)))
        }
    }

    /// Primitive type of geom `i`.
    pub fn geom_kind(&self, i: usize) -> GeomKind {
        assert!(i < self.ngeom(), "geom {i} out of range");
        // SAFETY: i < ngeom.
        let t = unsafe { *self.raw().geom_type.add(i) } as u32;
        match t {
            sys::mjGEOM_PLANE => GeomKind::Plane,
            sys::mjGEOM_HFIELD => GeomKind::HeightField,
            sys::mjGEOM_SPHERE => GeomKind::Sphere,
            sys::mjGEOM_CAPSULE => GeomKind::Capsule,
            sys::mjGEOM_ELLIPSOID => GeomKind::Ellipsoid,
            sys::mjGEOM_CYLINDER => GeomKind::Cylinder,
            sys::mjGEOM_BOX => GeomKind::Box,
            sys::mjGEOM_MESH => GeomKind::Mesh,
            other => GeomKind::Other(other as i32),
        }
    }

    /// Size parameters of geom `i` (meaning depends on [`GeomKind`]).
    pub fn geom_size(&self, i: usize) -> [f64; 3] {
        assert!(i < self.ngeom(), "geom {i} out of range");
        // SAFETY: geom_size has 3*ngeom entries.
        unsafe { *(self.raw().geom_size.add(3 * i) as *const [f64; 3]) }
    }

    /// Colour of geom `i` (`geom_rgba`, 0..1 each).
    pub fn geom_rgba(&self, i: usize) -> [f32; 4] {
        assert!(i < self.ngeom(), "geom {i} out of range");
        // SAFETY: geom_rgba has 4*ngeom entries.
        unsafe { *(self.raw().geom_rgba.add(4 * i) as *const [f32; 4]) }
    }

    /// Collision type bits of geom `i` (`geom_contype`). Two geoms may collide when the type of
    /// either meets the affinity of the other.
    pub fn geom_contype(&self, i: usize) -> u32 {
        assert!(i < self.ngeom(), "geom {i} out of range");
        // SAFETY: geom_contype has ngeom entries.
        unsafe { *self.raw().geom_contype.add(i) as u32 }
    }

    /// Collision affinity bits of geom `i` (`geom_conaffinity`).
    pub fn geom_conaffinity(&self, i: usize) -> u32 {
        assert!(i < self.ngeom(), "geom {i} out of range");
        // SAFETY: geom_conaffinity has ngeom entries.
        unsafe { *self.raw().geom_conaffinity.add(i) as u32 }
    }

    /// Bounding-sphere radius of geom `i` (`geom_rbound`).
    pub fn geom_rbound(&self, i: usize) -> f64 {
        assert!(i < self.ngeom(), "geom {i} out of range");
        // SAFETY: geom_rbound has ngeom entries.
        unsafe { *self.raw().geom_rbound.add(i) }
    }

    /// The height field of geom `i`, if it is one ([`GeomKind::HeightField`]).
    pub fn geom_height_field(&self, i: usize) -> Option<HeightField<'_>> {
        if self.geom_kind(i) != GeomKind::HeightField {
            return None;
        }
        let m = self.raw();
        // SAFETY: i < ngeom (checked by geom_kind); a height-field geom's dataid indexes the
        // model's height fields, whose size has 4 entries each, and whose data are nrow * ncol
        // floats from hfield_adr, inside the nhfielddata floats of hfield_data.
        unsafe {
            let id = usize::try_from(*m.geom_dataid.add(i)).ok().filter(|&h| h < m.nhfield as usize)?;
            let nrow = *m.hfield_nrow.add(id) as usize;
            let ncol = *m.hfield_ncol.add(id) as usize;
            let adr = *m.hfield_adr.add(id) as usize;
            let size = std::slice::from_raw_parts(m.hfield_size.add(4 * id), 4);
            if adr + nrow * ncol > m.nhfielddata as usize {
                return None;
            }
            let data = std::slice::from_raw_parts(m.hfield_data.add(adr), nrow * ncol);
            Some(HeightField { nrow, ncol, half_x_y: [size[0], size[1]], top: size[2], base: size[3], data })
        }
    }

    /// Friction coefficients of geom `i` (`geom_friction`: sliding, torsional, rolling).
    pub fn geom_friction(&self, i: usize) -> [f64; 3] {
        assert!(i < self.ngeom(), "geom {i} out of range");
        // SAFETY: geom_friction has 3*ngeom entries.
        unsafe { *(self.raw().geom_friction.add(3 * i) as *const [f64; 3]) }
    }

    /// Body that geom `i` belongs to.
    pub fn geom_body(&self, i: usize) -> usize {
        assert!(i < self.ngeom(), "geom {i} out of range");
        // SAFETY: geom_bodyid has ngeom entries.
        unsafe { *self.raw().geom_bodyid.add(i) as usize }
    }

    /// Parent of body `b` (the world body is its own parent).
    pub fn body_parent(&self, b: usize) -> usize {
        assert!(b < self.nbody(), "body {b} out of range");
        // SAFETY: body_parentid has nbody entries.
        unsafe { *self.raw().body_parentid.add(b) as usize }
    }

    /// Top-level ancestor of body `b` (the child of the world that holds it).
    pub fn body_root(&self, b: usize) -> usize {
        assert!(b < self.nbody(), "body {b} out of range");
        // SAFETY: body_rootid has nbody entries.
        unsafe { *self.raw().body_rootid.add(b) as usize }
    }

    /// Joints of body `b`, as a range of joint ids.
    pub fn body_joints(&self, b: usize) -> std::ops::Range<usize> {
        assert!(b < self.nbody(), "body {b} out of range");
        let m = self.raw();
        // SAFETY: body_jntadr/body_jntnum have nbody entries.
        let (adr, num) = unsafe { (*m.body_jntadr.add(b), *m.body_jntnum.add(b)) };
        if num <= 0 {
            0..0
        } else {
            adr as usize..(adr + num) as usize
        }
    }

    /// Kind of joint `j`.
    pub fn joint_kind(&self, j: usize) -> JointKind {
        assert!(j < self.njnt(), "joint {j} out of range");
        // SAFETY: jnt_type has njnt entries.
        let t = unsafe { *self.raw().jnt_type.add(j) } as u32;
        match t {
            sys::mjJNT_FREE => JointKind::Free,
            sys::mjJNT_BALL => JointKind::Ball,
            sys::mjJNT_SLIDE => JointKind::Slide,
            sys::mjJNT_HINGE => JointKind::Hinge,
            other => JointKind::Other(other as i32),
        }
    }

    /// Address of joint `j`'s first coordinate in qpos.
    pub fn joint_qpos_adr(&self, j: usize) -> usize {
        assert!(j < self.njnt(), "joint {j} out of range");
        // SAFETY: jnt_qposadr has njnt entries.
        unsafe { *self.raw().jnt_qposadr.add(j) as usize }
    }

    /// Address of joint `j`'s first DOF in qvel.
    pub fn joint_dof_adr(&self, j: usize) -> usize {
        assert!(j < self.njnt(), "joint {j} out of range");
        // SAFETY: jnt_dofadr has njnt entries.
        unsafe { *self.raw().jnt_dofadr.add(j) as usize }
    }

    /// Axis of joint `j` in its body's frame.
    pub fn joint_axis(&self, j: usize) -> [f64; 3] {
        assert!(j < self.njnt(), "joint {j} out of range");
        // SAFETY: jnt_axis has 3*njnt entries.
        unsafe { *(self.raw().jnt_axis.add(3 * j) as *const [f64; 3]) }
    }

    /// The model's reference configuration `qpos0`.
    pub fn qpos0(&self) -> &[f64] {
        // SAFETY: qpos0 has nq entries and lives as long as the model.
        unsafe { std::slice::from_raw_parts(self.raw().qpos0, self.nq()) }
    }
}
