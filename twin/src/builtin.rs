//! Files built into the library, so that a `wec` copied anywhere finds its defaults: the
//! mechanism (`urdf/wec.urdf`), the study's scenarios (`assets/scenarios/thesis/`) and the
//! default buoy database folder (`assets/hydro/buoy_r0.6_h1.2/`, every file of it).
//!
//! They are named `builtin:` + their repository path with the leading `assets/` dropped:
//! `builtin:urdf/wec.urdf`, `builtin:scenarios/thesis/ch3-case2.toml`,
//! `builtin:hydro/buoy_r0.6_h1.2`. A leading `assets/` is accepted too, and `.` and `..`
//! are resolved, so the relative paths inside the built-in files lead where they lead in
//! the repository (`builtin:scenarios/thesis/../../hydro/buoy_r0.6_h1.2` is the database
//! folder, `builtin:urdf/../assets/meshes/buoy.obj` is `builtin:meshes/buoy.obj`, which the
//! command line embeds). A path component starting with `builtin:` starts the name
//! wherever it is, so a scenario key `builtin:…` joined onto the scenario's folder still
//! names the built-in file.
//!
//! The readers here ([`read_to_string`], [`read_dir`], [`is_file`], [`is_dir`]) take
//! either kind of path: a built-in name or a file of the file system.

use std::io;
use std::path::{Component, Path, PathBuf};

/// What starts a built-in name.
pub const PREFIX: &str = "builtin:";

/// The default mechanism.
pub const URDF: &str = "builtin:urdf/wec.urdf";
/// The default buoy database folder.
pub const HYDRO_DATABASE: &str = "builtin:hydro/buoy_r0.6_h1.2";
/// The study's scenarios.
pub const THESIS_SCENARIOS: &str = "builtin:scenarios/thesis";
/// The scenarios of the identification tests (`wec validate --experiments`).
pub const EXPERIMENT_SCENARIOS: &str = "builtin:scenarios/experiments";

macro_rules! scenario {
    ($name:literal) => {
        (
            concat!("scenarios/thesis/", $name),
            include_bytes!(concat!("../../assets/scenarios/thesis/", $name)).as_slice(),
        )
    };
}

macro_rules! draft {
    ($d:literal) => {
        [
            draft!($d, ".1"),
            draft!($d, ".3"),
            draft!($d, ".hst"),
            draft!($d, ".json"),
            draft!($d, ".nc"),
        ]
    };
    ($d:literal, $ext:literal) => {
        (
            concat!("hydro/buoy_r0.6_h1.2/cap_", $d, $ext),
            include_bytes!(concat!("../../assets/hydro/buoy_r0.6_h1.2/cap_", $d, $ext)).as_slice(),
        )
    };
}

/// Every built-in file: (name without the prefix, bytes).
static FILES: [(&str, &[u8]); 11] = [
    (
        "urdf/wec.urdf",
        include_bytes!("../../urdf/wec.urdf").as_slice(),
    ),
    scenario!("ch3-case1.toml"),
    scenario!("ch3-case2.toml"),
    scenario!("ch3-case3.toml"),
    scenario!("ch4-irregular-pm.toml"),
    scenario!("ch4-regular-case2.toml"),
    scenario!("ch5-case1.toml"),
    scenario!("ch5-case2.toml"),
    scenario!("ch5-case3.toml"),
    scenario!("free-decay.toml"),
    (
        "scenarios/experiments/spin-down.toml",
        include_bytes!("../../assets/scenarios/experiments/spin-down.toml").as_slice(),
    ),
];

/// The database folder's files, five per draft.
static DATABASE: [[(&str, &[u8]); 5]; 13] = [
    draft!("d0.1500"),
    draft!("d0.1956"),
    draft!("d0.2169"),
    draft!("d0.2411"),
    draft!("d0.2867"),
    draft!("d0.3322"),
    draft!("d0.3414"),
    draft!("d0.3778"),
    draft!("d0.4233"),
    draft!("d0.4422"),
    draft!("d0.4689"),
    draft!("d0.5144"),
    draft!("d0.5600"),
];

/// Every built-in file as (name without the prefix, bytes), in a fixed order.
pub fn files() -> impl Iterator<Item = (&'static str, &'static [u8])> {
    FILES
        .iter()
        .copied()
        .chain(DATABASE.iter().flat_map(|d| d.iter().copied()))
}

/// The built-in path of a name (`urdf/wec.urdf` → `builtin:urdf/wec.urdf`).
pub fn path(name: &str) -> PathBuf {
    PathBuf::from(format!("{PREFIX}{name}"))
}

/// Whether `path` is a built-in name (has a component starting with `builtin:`).
pub fn is_builtin(path: &Path) -> bool {
    path.components().any(|c| match c {
        Component::Normal(s) => s.to_str().is_some_and(|s| s.starts_with(PREFIX)),
        _ => false,
    })
}

/// The normalised name (without the prefix; `""` for the root) a built-in path stands for:
/// from its last `builtin:` component on, `.` and `..` resolved, a leading `assets/`
/// dropped. `None` when `path` is not a built-in name or `..` climbs above the root.
pub fn name_of(path: &Path) -> Option<String> {
    let comps: Vec<Component<'_>> = path.components().collect();
    let start = comps.iter().rposition(|c| match c {
        Component::Normal(s) => s.to_str().is_some_and(|s| s.starts_with(PREFIX)),
        _ => false,
    })?;
    let mut parts: Vec<&str> = Vec::new();
    for (i, c) in comps[start..].iter().enumerate() {
        match c {
            Component::Normal(s) => {
                let s = s.to_str()?;
                let s = if i == 0 { &s[PREFIX.len()..] } else { s };
                if !s.is_empty() {
                    parts.push(s);
                }
            }
            Component::ParentDir => {
                parts.pop()?;
            }
            _ => {}
        }
    }
    if parts.first() == Some(&"assets") {
        parts.remove(0);
    }
    Some(parts.join("/"))
}

/// The canonical form of a path: `builtin:NAME` for a built-in name (see [`name_of`]),
/// the path unchanged otherwise.
pub fn normalise(path: &Path) -> PathBuf {
    match name_of(path) {
        Some(name) => self::path(&name),
        None => path.to_path_buf(),
    }
}

/// The bytes of a built-in file; `None` when `path` names no built-in file.
pub fn bytes(path: &Path) -> Option<&'static [u8]> {
    let name = name_of(path)?;
    files().find(|(n, _)| *n == name).map(|(_, b)| b)
}

/// Whether `name` (normalised, without the prefix) is a built-in folder.
fn is_builtin_dir(name: &str) -> bool {
    name.is_empty()
        || files().any(|(n, _)| {
            n.strip_prefix(name)
                .is_some_and(|rest| rest.starts_with('/'))
        })
}

fn not_found(path: &Path) -> io::Error {
    let names: Vec<&str> = FILES.iter().map(|(n, _)| *n).collect();
    io::Error::new(
        io::ErrorKind::NotFound,
        format!(
            "{} is not a built-in file (built in: {}, {HYDRO_DATABASE}/)",
            path.display(),
            names
                .iter()
                .map(|n| format!("{PREFIX}{n}"))
                .collect::<Vec<_>>()
                .join(", ")
        ),
    )
}

/// Reads a whole text file: a built-in file, or a file of the file system.
pub fn read_to_string(path: &Path) -> io::Result<String> {
    if !is_builtin(path) {
        return std::fs::read_to_string(path);
    }
    let bytes = bytes(path).ok_or_else(|| not_found(path))?;
    String::from_utf8(bytes.to_vec()).map_err(|e| {
        io::Error::new(
            io::ErrorKind::InvalidData,
            format!("{}: not UTF-8 text: {e}", path.display()),
        )
    })
}

/// Reads a whole file's bytes: a built-in file, or a file of the file system.
pub fn read(path: &Path) -> io::Result<Vec<u8>> {
    if !is_builtin(path) {
        return std::fs::read(path);
    }
    bytes(path)
        .map(<[u8]>::to_vec)
        .ok_or_else(|| not_found(path))
}

/// The entries of a folder (files and sub-folders), each as `path` joined with its name
/// (as `std::fs::read_dir` gives them): a built-in folder (sorted by name), or a folder
/// of the file system (in the order the system gives).
pub fn read_dir(path: &Path) -> io::Result<Vec<PathBuf>> {
    if !is_builtin(path) {
        return Ok(std::fs::read_dir(path)?
            .flatten()
            .map(|e| e.path())
            .collect());
    }
    let name = name_of(path).ok_or_else(|| not_found(path))?;
    if !is_builtin_dir(&name) {
        return Err(io::Error::new(
            io::ErrorKind::NotFound,
            format!("{} is not a built-in folder", path.display()),
        ));
    }
    let mut children: Vec<&str> = files()
        .filter_map(|(n, _)| {
            let rest = if name.is_empty() {
                n
            } else {
                n.strip_prefix(name.as_str())?.strip_prefix('/')?
            };
            rest.split('/').next()
        })
        .collect();
    children.sort_unstable();
    children.dedup();
    Ok(children.into_iter().map(|c| path.join(c)).collect())
}

/// Whether `path` is a file: a built-in file, or a file of the file system.
pub fn is_file(path: &Path) -> bool {
    if is_builtin(path) {
        bytes(path).is_some()
    } else {
        path.is_file()
    }
}

/// Whether `path` is a folder: a built-in folder, or a folder of the file system.
pub fn is_dir(path: &Path) -> bool {
    if is_builtin(path) {
        name_of(path).is_some_and(|n| is_builtin_dir(&n))
    } else {
        path.is_dir()
    }
}

/// Whether `path` exists: a built-in file or folder, or anything in the file system.
pub fn exists(path: &Path) -> bool {
    is_file(path) || is_dir(path)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn repo() -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
    }

    #[test]
    fn names_resolve_relative_parts() {
        let n = |s: &str| name_of(Path::new(s));
        assert_eq!(n("builtin:urdf/wec.urdf").as_deref(), Some("urdf/wec.urdf"));
        assert_eq!(
            n("builtin:scenarios/thesis/../../hydro/buoy_r0.6_h1.2").as_deref(),
            Some("hydro/buoy_r0.6_h1.2")
        );
        assert_eq!(
            n("builtin:urdf/../assets/meshes/buoy.obj").as_deref(),
            Some("meshes/buoy.obj")
        );
        assert_eq!(
            n("/tmp/x/builtin:hydro/buoy_r0.6_h1.2/./cap_d0.1500.1").as_deref(),
            Some("hydro/buoy_r0.6_h1.2/cap_d0.1500.1")
        );
        assert_eq!(n("builtin:").as_deref(), Some(""));
        assert_eq!(n("builtin:urdf/../.."), None);
        assert_eq!(n("/tmp/urdf/wec.urdf"), None);
    }

    #[test]
    fn embedded_files_equal_the_repository() {
        for (name, bytes) in files() {
            let on_disk = match name.split_once('/') {
                Some(("urdf", _)) => repo().join(name),
                _ => repo().join("assets").join(name),
            };
            assert_eq!(std::fs::read(&on_disk).unwrap(), bytes, "{name}");
        }
        // Every file of the database folder and of the thesis scenarios is built in.
        for (dir, builtin_dir) in [
            ("assets/hydro/buoy_r0.6_h1.2", HYDRO_DATABASE),
            ("assets/scenarios/thesis", THESIS_SCENARIOS),
            ("assets/scenarios/experiments", EXPERIMENT_SCENARIOS),
        ] {
            let mut disk: Vec<String> = std::fs::read_dir(repo().join(dir))
                .unwrap()
                .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                .collect();
            disk.sort();
            let embedded: Vec<String> = read_dir(Path::new(builtin_dir))
                .unwrap()
                .iter()
                .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
                .collect();
            assert_eq!(disk, embedded, "{dir}");
        }
    }

    #[test]
    fn readers_take_both_kinds_of_path() {
        let urdf = read_to_string(Path::new(URDF)).unwrap();
        assert!(urdf.contains("<robot name=\"wec\">"));
        assert!(is_dir(Path::new(HYDRO_DATABASE)));
        assert!(is_dir(Path::new("builtin:")));
        assert!(!is_file(Path::new(HYDRO_DATABASE)));
        assert!(is_file(Path::new(
            "builtin:scenarios/thesis/../../hydro/buoy_r0.6_h1.2/cap_d0.2169.hst"
        )));
        assert!(!exists(Path::new("builtin:hydro/none")));
        let top: Vec<String> = read_dir(Path::new("builtin:"))
            .unwrap()
            .iter()
            .filter_map(|p| name_of(p))
            .collect();
        assert_eq!(top, ["hydro", "scenarios", "urdf"]);
        let e = read_to_string(Path::new("builtin:urdf/none.urdf")).unwrap_err();
        assert_eq!(e.kind(), io::ErrorKind::NotFound);
        assert!(e.to_string().contains("builtin:urdf/wec.urdf"), "{e}");
        assert!(read_dir(Path::new(URDF)).is_err());
        let t = tempfile::tempdir().unwrap();
        std::fs::write(t.path().join("a.txt"), "a").unwrap();
        assert_eq!(read_to_string(&t.path().join("a.txt")).unwrap(), "a");
        assert_eq!(read_dir(t.path()).unwrap(), [t.path().join("a.txt")]);
        assert!(is_dir(t.path()) && is_file(&t.path().join("a.txt")));
    }
}
