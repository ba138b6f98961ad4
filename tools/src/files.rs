//! Writing files without losing anybody's: new files are created, never written through a
//! symbolic link, and a file is replaced only where the caller knows it is dcil's.
//!
//! Every write goes through a temporary sibling created with `O_CREAT | O_EXCL` (which never
//! follows a link), is fsynced, and takes its name in one rename: a reader sees the old file
//! or the new one, never half of one. A rename replaces a link itself, not what it points to.

use std::fs::{self, File};
use std::io::Write as _;
use std::path::{Path, PathBuf};

/// The marker file of a directory dcil made (a run directory, a sweep's output).
pub const MARKER: &str = ".dcil-run";
/// The first line of [`MARKER`]: only a directory whose marker starts so is dcil's.
pub const MARKER_TEXT: &str = "dcil run directory\n";
/// How the temporary file of a write is named: `.NAME.dcil-tmp-NONCE`.
const TMP_TAG: &str = ".dcil-tmp-";

/// `path: error`.
pub fn io(p: &Path, e: std::io::Error) -> String {
    format!("{}: {e}", p.display())
}

/// A name part no other process picks at the same moment: this process's id, the time and a
/// counter (so two processes that are both PID 1 in their namespaces still differ).
pub fn nonce() -> String {
    use std::sync::atomic::{AtomicU64, Ordering};
    static COUNT: AtomicU64 = AtomicU64::new(0);
    let t = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as u64);
    let mut bytes = Vec::with_capacity(24);
    bytes.extend_from_slice(&t.to_le_bytes());
    bytes.extend_from_slice(&u64::from(std::process::id()).to_le_bytes());
    bytes.extend_from_slice(&COUNT.fetch_add(1, Ordering::Relaxed).to_le_bytes());
    // Also the address of a stack value: differs between processes started in the same
    // nanosecond (address-space randomisation).
    let here = 0u8;
    bytes.extend_from_slice(&(std::ptr::addr_of!(here) as usize as u64).to_le_bytes());
    format!("{:016x}", dcil_train::export::fnv1a(&bytes))
}

/// The parent directory of `path` (`.` for a bare name).
pub fn parent_of(path: &Path) -> PathBuf {
    path.parent()
        .filter(|p| !p.as_os_str().is_empty())
        .map_or_else(|| PathBuf::from("."), Path::to_path_buf)
}

/// Whether `name` is the temporary file of one of `names` (a write that a kill cut short).
pub fn is_tmp_of(name: &str, ours: impl Fn(&str) -> bool) -> bool {
    name.strip_prefix('.')
        .and_then(|n| n.split_once(TMP_TAG))
        .is_some_and(|(base, _)| ours(base))
}

/// Whether `dir` is a real directory (not a link) holding dcil's marker.
pub fn is_dcil_dir(dir: &Path) -> bool {
    let marker = dir.join(MARKER);
    fs::symlink_metadata(dir).is_ok_and(|m| m.is_dir())
        && fs::symlink_metadata(&marker).is_ok_and(|m| m.is_file())
        && fs::read(&marker).is_ok_and(|b| b.starts_with(MARKER_TEXT.as_bytes()))
}

/// `bytes` in a new temporary sibling of `path`, fsynced; its path.
fn temp_with(path: &Path, bytes: &[u8]) -> Result<PathBuf, String> {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .ok_or_else(|| format!("{}: not a file name", path.display()))?;
    let tmp = parent_of(path).join(format!(".{name}{TMP_TAG}{}", nonce()));
    let mut f = File::options()
        .write(true)
        .create_new(true)
        .open(&tmp)
        .map_err(|e| io(&tmp, e))?;
    let written = f.write_all(bytes).and_then(|()| f.sync_all());
    if let Err(e) = written {
        let _ = fs::remove_file(&tmp);
        return Err(io(&tmp, e));
    }
    Ok(tmp)
}

/// Makes the new file `path` with `bytes`; refuses if anything (a file, a link, even a
/// dangling one) has that name.
pub fn write_new(path: &Path, bytes: &[u8]) -> Result<(), String> {
    if fs::symlink_metadata(path).is_ok() {
        return Err(format!(
            "{} exists: dcil does not replace a file it did not write",
            path.display()
        ));
    }
    let tmp = temp_with(path, bytes)?;
    let placed = rename_new(&tmp, path);
    if placed.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    placed?;
    sync_dir(&parent_of(path))
}

/// Writes `bytes` to `path`, replacing what is there if it is a regular file (the caller knows
/// it is dcil's); a link or a directory under that name is refused, not followed.
pub fn replace(path: &Path, bytes: &[u8]) -> Result<(), String> {
    refuse_link(path)?;
    let tmp = temp_with(path, bytes)?;
    if let Err(e) = fs::rename(&tmp, path) {
        let _ = fs::remove_file(&tmp);
        return Err(io(path, e));
    }
    Ok(())
}

/// [`replace`], then the folder synced, so that the new file survives a crash too (a killed
/// task leaves no half record, and a finished one keeps its record).
pub fn replace_durably(path: &Path, bytes: &[u8]) -> Result<(), String> {
    replace(path, bytes)?;
    sync_dir(&parent_of(path))
}

/// Refuses a link or a non-file under `path` (nothing there is fine).
pub fn refuse_link(path: &Path) -> Result<(), String> {
    match fs::symlink_metadata(path) {
        Ok(m) if m.file_type().is_symlink() => Err(format!(
            "{} is a symbolic link: dcil writes no file through a link",
            path.display()
        )),
        Ok(m) if !m.is_file() => Err(format!("{}: is not a regular file", path.display())),
        _ => Ok(()),
    }
}

/// Renames `from` to `to`, failing if `to` exists (a file, a link or a directory, even an
/// empty one).
pub fn rename_new(from: &Path, to: &Path) -> Result<(), String> {
    #[cfg(target_os = "linux")]
    {
        use rustix::fs::{CWD, RenameFlags, renameat_with};
        match renameat_with(CWD, from, CWD, to, RenameFlags::NOREPLACE) {
            Ok(()) => Ok(()),
            Err(rustix::io::Errno::EXIST) => Err(format!("{}: exists", to.display())),
            // A file system without RENAME_NOREPLACE: a hard link is create-new too.
            Err(rustix::io::Errno::INVAL | rustix::io::Errno::NOSYS) if from.is_file() => {
                fs::hard_link(from, to).map_err(|e| io(to, e))?;
                fs::remove_file(from).map_err(|e| io(from, e))
            }
            Err(e) => Err(format!("{} → {}: {e}", from.display(), to.display())),
        }
    }
    #[cfg(not(target_os = "linux"))]
    {
        if fs::symlink_metadata(to).is_ok() {
            return Err(format!("{}: exists", to.display()));
        }
        fs::rename(from, to).map_err(|e| io(to, e))
    }
}

/// Makes `path` durable in its directory.
pub fn sync_dir(dir: &Path) -> Result<(), String> {
    File::open(dir)
        .and_then(|d| d.sync_all())
        .map_err(|e| io(dir, e))
}

/// Fsyncs every regular file directly in `dir`, then `dir` itself.
pub fn sync_all_in(dir: &Path) -> Result<(), String> {
    for e in fs::read_dir(dir).map_err(|e| io(dir, e))? {
        let e = e.map_err(|e| io(dir, e))?;
        if e.file_type().is_ok_and(|t| t.is_file()) {
            let p = e.path();
            File::open(&p)
                .and_then(|f| f.sync_all())
                .map_err(|x| io(&p, x))?;
        }
    }
    sync_dir(dir)
}

/// A private folder for drawing figures before they are put in place: `.dcil-draw-NONCE` in
/// `dir` (so that the final rename stays on one file system). Removed when dropped.
#[derive(Debug)]
pub struct Scratch(PathBuf);

impl Scratch {
    /// Makes the folder in `dir`.
    pub fn new(dir: &Path) -> Result<Self, String> {
        let p = dir.join(format!(".dcil-draw-{}", nonce()));
        fs::create_dir(&p).map_err(|e| io(&p, e))?;
        Ok(Self(p))
    }

    /// Its path.
    pub fn path(&self) -> &Path {
        &self.0
    }

    /// Moves every file drawn into it to `dest`: a name that exists there is replaced only
    /// where `may_replace(name)` says it is dcil's, and then only if it is a regular file.
    /// The paths now in `dest`.
    pub fn publish(
        &self,
        dest: &Path,
        may_replace: &dyn Fn(&str) -> bool,
    ) -> Result<Vec<PathBuf>, String> {
        let mut names: Vec<String> = fs::read_dir(&self.0)
            .map_err(|e| io(&self.0, e))?
            .filter_map(|e| e.ok()?.file_name().into_string().ok())
            .collect();
        names.sort();
        // Every name is checked before any file moves: all or nothing.
        for n in &names {
            let to = dest.join(n);
            if fs::symlink_metadata(&to).is_ok() {
                if !may_replace(n) {
                    return Err(format!(
                        "{} exists and dcil did not write it (give --out a new folder)",
                        to.display()
                    ));
                }
                refuse_link(&to)?;
            }
        }
        let mut out = Vec::with_capacity(names.len());
        for n in &names {
            let (from, to) = (self.0.join(n), dest.join(n));
            File::open(&from)
                .and_then(|f| f.sync_all())
                .map_err(|e| io(&from, e))?;
            if may_replace(n) {
                fs::rename(&from, &to).map_err(|e| io(&to, e))?;
            } else {
                rename_new(&from, &to)?;
            }
            out.push(to);
        }
        sync_dir(dest)?;
        Ok(out)
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = fs::remove_dir_all(&self.0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("dcil-files-{name}-{}", std::process::id()));
        let _ = fs::remove_dir_all(&d);
        fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn new_files_never_replace_and_never_follow_links() {
        let d = dir("new");
        let outside = d.join("outside.txt");
        fs::write(&outside, b"user").unwrap();
        std::os::unix::fs::symlink(&outside, d.join("link")).unwrap();
        std::os::unix::fs::symlink(d.join("nowhere"), d.join("dangling")).unwrap();
        for name in ["link", "dangling", "outside.txt"] {
            assert!(
                write_new(&d.join(name), b"x")
                    .unwrap_err()
                    .contains("exists")
            );
        }
        assert!(replace(&d.join("link"), b"x").unwrap_err().contains("link"));
        assert_eq!(fs::read(&outside).unwrap(), b"user");
        assert!(!d.join("nowhere").exists());
        write_new(&d.join("fresh"), b"new").unwrap();
        assert_eq!(fs::read(d.join("fresh")).unwrap(), b"new");
        replace(&d.join("fresh"), b"newer").unwrap();
        assert_eq!(fs::read(d.join("fresh")).unwrap(), b"newer");
        // No temporary file is left behind.
        let left: Vec<_> = fs::read_dir(&d)
            .unwrap()
            .filter_map(|e| e.ok()?.file_name().into_string().ok())
            .filter(|n| n.contains(TMP_TAG))
            .collect();
        assert!(left.is_empty(), "{left:?}");
        let _ = fs::remove_dir_all(&d);
    }

    #[test]
    fn publishing_replaces_only_what_may_be_replaced() {
        let d = dir("publish");
        fs::write(d.join("maze.png"), b"user's").unwrap();
        let s = Scratch::new(&d).unwrap();
        fs::write(s.path().join("maze.png"), b"drawn").unwrap();
        fs::write(s.path().join("maze.svg"), b"drawn").unwrap();
        assert!(s.publish(&d, &|_| false).unwrap_err().contains("exists"));
        // All or nothing: maze.svg was not moved either.
        assert!(!d.join("maze.svg").exists());
        assert_eq!(fs::read(d.join("maze.png")).unwrap(), b"user's");
        let put = s.publish(&d, &|_| true).unwrap();
        assert_eq!(put.len(), 2);
        assert_eq!(fs::read(d.join("maze.png")).unwrap(), b"drawn");
        drop(s);
        assert_eq!(fs::read_dir(&d).unwrap().count(), 2);
        let _ = fs::remove_dir_all(&d);
    }

    #[test]
    fn temporary_names_are_recognised() {
        assert!(is_tmp_of(".config.toml.dcil-tmp-00ff", |n| n == "config.toml"));
        assert!(!is_tmp_of("config.tmp", |n| n == "config.toml"));
        assert!(!is_tmp_of(".notes.txt.dcil-tmp-1", |n| n == "config.toml"));
        assert_ne!(nonce(), nonce());
    }
}
