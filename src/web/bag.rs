//! BlueOS's settings store ("bag of holding"), which Cockpit keeps its
//! settings, views and joystick mapping in: one JSON document whose
//! objects are folders, addressed by `/`-separated paths. A set of `a/b/c`
//! makes the folders `a` and `a/b` as needed; a get of `a` is its subtree,
//! `*` the whole document; a missing path is an error (BlueOS answers it
//! 400 `{"detail":"Invalid path"}`, which Cockpit reads as "not there").
//!
//! The document lives in the daemon's data folder (`bag.json`), rewritten
//! whole and atomically (a temporary file, synced, renamed over) after each
//! set, before the set is answered: a power cut leaves the old document or
//! the new one. A set whose body is not JSON, or that would make the
//! document too large, changes nothing.
//!
//! In: paths and JSON values from [`super::blueos`]'s routes. Out: subtrees,
//! and the file.

use std::path::{Path, PathBuf};
use std::sync::Mutex;

use serde_json::{Map, Value};

/// The largest body one set takes (Cockpit's largest, a views profile with
/// its widgets, is some tens of kB).
pub const MAX_BODY_BYTES: usize = 4 << 20;

/// The largest document kept.
pub const MAX_DOCUMENT_BYTES: usize = 32 << 20;

/// Why a get or a set was refused.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum BagError {
    /// No such path (BlueOS's words, which Cockpit tests for).
    #[error("Invalid path")]
    InvalidPath,
    #[error("{0:?} holds a value, not a folder: nothing stored")]
    NotAFolder(String),
    #[error("the body is not JSON ({0}): nothing stored")]
    NotJson(String),
    #[error("the store would hold {0} bytes, more than {MAX_DOCUMENT_BYTES}: nothing stored")]
    TooLarge(usize),
    #[error("{path}: {err}")]
    Io { path: PathBuf, err: String },
}

/// A path's folders and name, without empty parts (`a//b/` is `a/b`).
fn parts(path: &str) -> Vec<&str> {
    path.split('/').filter(|p| !p.is_empty()).collect()
}

/// The value at `path` (`*` or nothing: the whole document).
pub fn get_at<'a>(doc: &'a Value, path: &str) -> Option<&'a Value> {
    if path.trim_matches('/') == "*" {
        return Some(doc);
    }
    parts(path)
        .iter()
        .try_fold(doc, |v, p| v.as_object().and_then(|o| o.get(*p)))
}

/// Sets `path` to `value`, making the folders on the way. A part of the
/// way that holds a value (not an object) is refused and nothing changes.
pub fn set_at(doc: &mut Value, path: &str, value: Value) -> Result<(), BagError> {
    let parts = parts(path);
    let Some((last, folders)) = parts.split_last() else {
        return Err(BagError::InvalidPath);
    };
    if !doc.is_object() {
        *doc = Value::Object(Map::new());
    }
    let mut here = doc;
    for (i, p) in folders.iter().enumerate() {
        let obj = here
            .as_object_mut()
            .ok_or_else(|| BagError::NotAFolder(folders[..i].join("/")))?;
        here = obj
            .entry(p.to_string())
            .or_insert_with(|| Value::Object(Map::new()));
    }
    let obj = here
        .as_object_mut()
        .ok_or_else(|| BagError::NotAFolder(folders.join("/")))?;
    obj.insert(last.to_string(), value);
    Ok(())
}

/// A set's body as the value to store: empty is `null`.
pub fn body_value(body: &[u8]) -> Result<Value, BagError> {
    if body.iter().all(u8::is_ascii_whitespace) {
        return Ok(Value::Null);
    }
    serde_json::from_slice(body).map_err(|e| BagError::NotJson(e.to_string()))
}

/// The store: the document and where it is kept.
pub struct Bag {
    doc: Mutex<Value>,
    file: Option<PathBuf>,
    /// Held while the file is written, so writes land in the order of the
    /// sets (each writes the document as it is when it gets the lock).
    writing: tokio::sync::Mutex<()>,
}

impl Bag {
    /// The store kept in `file` (read now if it exists), or in memory only.
    /// A file that cannot be read as JSON is set aside as `bag.json.broken`
    /// (said in the log, nothing of it lost) and the store starts empty.
    pub fn open(file: Option<PathBuf>) -> Bag {
        let doc = file.as_deref().map_or(Value::Null, load);
        Bag {
            doc: Mutex::new(doc),
            file,
            writing: tokio::sync::Mutex::new(()),
        }
    }

    /// The subtree at `path`.
    pub fn get(&self, path: &str) -> Result<Value, BagError> {
        let doc = self.doc.lock().unwrap_or_else(|e| e.into_inner());
        get_at(&doc, path).cloned().ok_or(BagError::InvalidPath)
    }

    /// Sets `path` to `value` and writes the file before it returns.
    pub async fn set(&self, path: &str, value: Value) -> Result<(), BagError> {
        {
            let mut doc = self.doc.lock().unwrap_or_else(|e| e.into_inner());
            let mut new = doc.clone();
            set_at(&mut new, path, value)?;
            let size = serde_json::to_vec(&new).map_or(usize::MAX, |b| b.len());
            if size > MAX_DOCUMENT_BYTES {
                return Err(BagError::TooLarge(size));
            }
            *doc = new;
        }
        let Some(file) = self.file.clone() else {
            return Ok(());
        };
        let _turn = self.writing.lock().await;
        let bytes = {
            let doc = self.doc.lock().unwrap_or_else(|e| e.into_inner());
            serde_json::to_vec_pretty(&*doc).unwrap_or_default()
        };
        let io = |err: String| BagError::Io {
            path: file.clone(),
            err,
        };
        let target = file.clone();
        tokio::task::spawn_blocking(move || write_atomic(&target, &bytes))
            .await
            .map_err(|e| io(e.to_string()))?
            .map_err(|e| io(e.to_string()))
    }
}

/// The document in `file`: null when there is none, and when it is not
/// JSON (the file then moved aside).
fn load(file: &Path) -> Value {
    let bytes = match std::fs::read(file) {
        Ok(b) => b,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Value::Null,
        Err(e) => {
            tracing::error!("{}: {e}; the settings store starts empty", file.display());
            return Value::Null;
        }
    };
    match serde_json::from_slice::<Value>(&bytes) {
        Ok(v) => v,
        Err(e) => {
            let aside = file.with_extension("json.broken");
            let moved = std::fs::rename(file, &aside);
            tracing::error!(
                "{}: line {}: {e}; the settings store starts empty{}",
                file.display(),
                e.line(),
                match moved {
                    Ok(()) => format!(", the file kept as {}", aside.display()),
                    Err(m) => format!(" (could not move it aside: {m})"),
                }
            );
            Value::Null
        }
    }
}

/// Writes `bytes` to `file` so that a crash leaves the old file or the new
/// one: a temporary file beside it, synced, renamed over it, the folder
/// synced.
pub fn write_atomic(file: &Path, bytes: &[u8]) -> std::io::Result<()> {
    use std::io::Write;
    let dir = file.parent().filter(|d| !d.as_os_str().is_empty());
    if let Some(d) = dir {
        std::fs::create_dir_all(d)?;
    }
    let tmp = file.with_extension("json.tmp");
    {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
    }
    std::fs::rename(&tmp, file)?;
    if let Some(d) = dir {
        std::fs::File::open(d)?.sync_all()?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn paths_are_folders_of_one_document() {
        let mut doc = Value::Null;
        set_at(&mut doc, "a/b/c", json!(1)).unwrap();
        set_at(&mut doc, "a/b/d", json!({"x": "y"})).unwrap();
        set_at(&mut doc, "/a//e/", json!("s")).unwrap();
        assert_eq!(
            get_at(&doc, "a"),
            Some(&json!({"b": {"c": 1, "d": {"x": "y"}}, "e": "s"}))
        );
        assert_eq!(get_at(&doc, "a/b/d/x"), Some(&json!("y")));
        assert_eq!(get_at(&doc, "*"), Some(&doc));
        assert_eq!(get_at(&doc, "a/nope"), None);
        assert_eq!(get_at(&doc, "a/b/c/deeper"), None);
        // Replacing a value is fine; making a folder of one is refused and
        // changes nothing.
        set_at(&mut doc, "a/b/c", json!(2)).unwrap();
        let before = doc.clone();
        assert_eq!(
            set_at(&mut doc, "a/b/c/d", json!(3)),
            Err(BagError::NotAFolder("a/b/c".into()))
        );
        assert_eq!(doc, before);
        assert_eq!(set_at(&mut doc, "/", json!(3)), Err(BagError::InvalidPath));
    }

    #[test]
    fn bodies_are_json_or_empty() {
        assert_eq!(body_value(b""), Ok(Value::Null));
        assert_eq!(body_value(b" \n"), Ok(Value::Null));
        assert_eq!(body_value(b"\"uuid\""), Ok(json!("uuid")));
        assert_eq!(body_value(b"{\"a\":[1,2]}"), Ok(json!({"a": [1, 2]})));
        assert!(matches!(body_value(b"{nope"), Err(BagError::NotJson(_))));
    }

    #[test]
    fn the_store_is_kept_across_a_restart_and_a_broken_file_is_set_aside() {
        let dir = std::env::temp_dir().join(format!("rovpilot-bag-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let file = dir.join("bag.json");
        let rt = tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()
            .unwrap();
        let bag = Bag::open(Some(file.clone()));
        assert_eq!(bag.get("cockpit"), Err(BagError::InvalidPath));
        rt.block_on(bag.set("cockpit/settings-v2/u/k", json!({"value": 1})))
            .unwrap();
        rt.block_on(bag.set("cockpit/id", Value::Null)).unwrap();
        let big = Value::String("x".repeat(MAX_DOCUMENT_BYTES));
        assert!(matches!(
            rt.block_on(bag.set("cockpit/big", big)),
            Err(BagError::TooLarge(_))
        ));
        drop(bag);
        let again = Bag::open(Some(file.clone()));
        assert_eq!(
            again.get("cockpit").unwrap(),
            json!({"settings-v2": {"u": {"k": {"value": 1}}}, "id": null})
        );
        assert!(!file.with_extension("json.tmp").exists());
        std::fs::write(&file, "{\"half\": ").unwrap();
        let fresh = Bag::open(Some(file.clone()));
        assert_eq!(fresh.get("half"), Err(BagError::InvalidPath));
        assert_eq!(
            std::fs::read_to_string(file.with_extension("json.broken")).unwrap(),
            "{\"half\": "
        );
        let _ = std::fs::remove_dir_all(&dir);
    }
}
