//! Output files that appear whole or not at all.
//!
//! Every output is written to a hidden temporary file in the destination's own directory and
//! renamed over the destination only once it is complete (a rename within one file system is
//! atomic). A command that fails — a bad input found late, a full disk, a second output that
//! cannot be written — therefore leaves no half-written file and never clobbers the user's
//! existing one: the temporary is removed when its [`Staged`] is dropped uncommitted.

use std::fs;
use std::io;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU32, Ordering};

/// An output being written: [`Staged::path`] to write to, [`Staged::commit`] to publish it.
#[derive(Debug)]
pub struct Staged {
    temp: PathBuf,
    dest: PathBuf,
    committed: bool,
}

impl Staged {
    /// Prepares an output at `dest`, checking that its directory exists and that `dest` is not
    /// a directory. Nothing is created yet.
    ///
    /// # Errors
    /// A one-line message naming `flag` and `dest`.
    pub fn new(flag: &str, dest: &Path) -> Result<Self, String> {
        static COUNTER: AtomicU32 = AtomicU32::new(0);
        let file_name = dest
            .file_name()
            .ok_or_else(|| format!("{flag} {}: not a file name", dest.display()))?
            .to_string_lossy()
            .into_owned();
        let dir = match dest.parent() {
            Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
            _ => PathBuf::from("."),
        };
        if !dir.is_dir() {
            return Err(format!("{flag} {}: directory {} does not exist", dest.display(), dir.display()));
        }
        if dest.is_dir() {
            return Err(format!("{flag} {}: is a directory", dest.display()));
        }
        // The original name ends the temporary one, so writers that choose by extension
        // (`.gz`) see the same extension.
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        let temp = dir.join(format!(".tmp-{}-{n}-{file_name}", std::process::id()));
        Ok(Self { temp, dest: dest.to_path_buf(), committed: false })
    }

    /// Where to write the content.
    pub fn path(&self) -> &Path {
        &self.temp
    }

    /// The final name.
    pub fn dest(&self) -> &Path {
        &self.dest
    }

    /// Writes `bytes` to the temporary file.
    ///
    /// # Errors
    /// A one-line message naming the destination.
    pub fn write_bytes(&self, bytes: &[u8]) -> Result<(), String> {
        fs::write(&self.temp, bytes).map_err(|e| self.failed(&e))
    }

    /// A message for a failure writing this output.
    pub fn failed(&self, e: &dyn std::fmt::Display) -> String {
        format!("cannot write {}: {e}", self.dest.display())
    }

    /// Renames the complete temporary file over the destination.
    ///
    /// # Errors
    /// A one-line message naming the destination; the temporary file is removed.
    pub fn commit(mut self) -> Result<(), String> {
        match fs::rename(&self.temp, &self.dest) {
            Ok(()) => {
                self.committed = true;
                Ok(())
            }
            Err(e) => Err(self.failed(&e)),
        }
    }
}

impl Drop for Staged {
    fn drop(&mut self) {
        if !self.committed {
            match fs::remove_file(&self.temp) {
                Ok(()) => {}
                Err(e) if e.kind() == io::ErrorKind::NotFound => {}
                Err(e) => eprintln!("firetrack: could not remove {}: {e}", self.temp.display()),
            }
        }
    }
}

/// A directory made for a command's outputs, removed again (with every parent made for it)
/// unless [`NewDir::keep`] is called: a command that fails after making it leaves no empty
/// folder behind. Only directories this made, and only empty ones, are ever removed.
#[derive(Debug)]
pub struct NewDir {
    /// The directories made, deepest first.
    made: Vec<PathBuf>,
    kept: bool,
}

impl NewDir {
    /// Checks that `dir` is a directory or could be made one, without making anything.
    ///
    /// # Errors
    /// A one-line message naming `flag`, `dir` and the part of it that is not a directory.
    pub fn check(flag: &str, dir: &Path) -> Result<(), String> {
        let Some(existing) = dir.ancestors().find(|a| a.as_os_str().is_empty() || a.exists()) else {
            return Ok(());
        };
        if existing.as_os_str().is_empty() || existing.is_dir() {
            Ok(())
        } else if existing == dir {
            Err(format!("{flag} {}: is not a directory", dir.display()))
        } else {
            Err(format!("{flag} {}: {} is not a directory", dir.display(), existing.display()))
        }
    }

    /// Makes `dir` (and its missing parents) unless it exists.
    ///
    /// # Errors
    /// A one-line message naming `flag` and `dir`.
    pub fn create(flag: &str, dir: &Path) -> Result<Self, String> {
        Self::check(flag, dir)?;
        let made = dir
            .ancestors()
            .take_while(|a| !a.as_os_str().is_empty() && !a.exists())
            .map(Path::to_path_buf)
            .collect();
        fs::create_dir_all(dir)
            .map_err(|e| format!("{flag} {}: cannot create the directory: {e}", dir.display()))?;
        Ok(Self { made, kept: false })
    }

    /// Keeps the directory: the command succeeded.
    pub fn keep(mut self) {
        self.kept = true;
    }
}

impl Drop for NewDir {
    fn drop(&mut self) {
        if !self.kept {
            // `remove_dir` refuses a directory that is not empty: nothing else is lost.
            for dir in &self.made {
                let _ = fs::remove_dir(dir);
            }
        }
    }
}

/// Publishes every staged output, in order.
///
/// # Errors
/// The first failure; outputs after it are not published (their temporaries are removed).
pub fn commit_all(staged: Vec<Staged>) -> Result<(), String> {
    staged.into_iter().try_for_each(Staged::commit)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("firetrack-output-{name}-{}", std::process::id()));
        fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn dropped_uncommitted_leaves_the_old_file() {
        let dir = scratch("drop");
        let dest = dir.join("out.csv.gz");
        fs::write(&dest, "old").unwrap();
        {
            let staged = Staged::new("--out", &dest).unwrap();
            assert!(staged.path().to_string_lossy().ends_with("out.csv.gz"));
            staged.write_bytes(b"half").unwrap();
            assert!(staged.path().exists());
        }
        assert_eq!(fs::read_to_string(&dest).unwrap(), "old");
        assert_eq!(fs::read_dir(&dir).unwrap().count(), 1, "temporary left behind");
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn commit_replaces() {
        let dir = scratch("commit");
        let dest = dir.join("out.svg");
        fs::write(&dest, "old").unwrap();
        let staged = Staged::new("--out", &dest).unwrap();
        staged.write_bytes(b"new").unwrap();
        commit_all(vec![staged]).unwrap();
        assert_eq!(fs::read_to_string(&dest).unwrap(), "new");
        assert_eq!(fs::read_dir(&dir).unwrap().count(), 1);
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_new_directory_is_removed_unless_kept() {
        let dir = scratch("newdir");
        let out = dir.join("a/b/c");
        drop(NewDir::create("--out", &out).unwrap());
        assert!(!dir.join("a").exists(), "the directories made are removed");
        NewDir::create("--out", &out).unwrap().keep();
        assert!(out.is_dir());
        // One that existed stays, and so does one that is not empty.
        drop(NewDir::create("--out", &out).unwrap());
        assert!(out.is_dir());
        let other = dir.join("d/e");
        let made = NewDir::create("--out", &other).unwrap();
        fs::write(other.join("kept.txt"), "x").unwrap();
        drop(made);
        assert!(other.join("kept.txt").exists());
        let file = dir.join("file");
        fs::write(&file, "x").unwrap();
        let e = NewDir::check("--out", &file.join("sub")).unwrap_err();
        assert!(e.ends_with("file is not a directory"), "{e}");
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn missing_directory_is_named() {
        let err = Staged::new("--out", Path::new("/nonexistent-firetrack/dir/x.png")).unwrap_err();
        assert!(err.contains("--out") && err.contains("does not exist"), "{err}");
    }
}
