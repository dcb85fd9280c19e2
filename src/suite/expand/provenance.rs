//! Where each part of a configuration came from: the suite path of every value, so a
//! problem is reported at the grid entry, experiment, `defaults` or environment that set it.

use crate::suite::path::{Path, Seg};
use serde_json::Value;
use std::collections::BTreeMap;

/// Where each part of a configuration came from: config-relative path -> suite path.
#[derive(Default, Clone)]
pub(crate) struct Provenance(pub(super) BTreeMap<Vec<Seg>, Path>);

impl Provenance {
    pub(super) fn set(&mut self, at: &[Seg], source: Path, value: &Value) {
        self.0
            .retain(|k, _| !(k.len() >= at.len() && k[..at.len()] == *at));
        if let Value::Object(m) = value {
            for k in m.keys() {
                let mut p = at.to_vec();
                p.push(Seg::Key(k.clone()));
                self.0.insert(p, source.key(k));
            }
        }
        self.0.insert(at.to_vec(), source);
    }

    pub(crate) fn get(&self, at: &[Seg]) -> Option<Path> {
        self.0.get(at).cloned()
    }

    /// The suite path of a config-relative path (longest known prefix, then the rest).
    pub(crate) fn map(&self, at: &[Seg], fallback: &Path) -> Path {
        for n in (0..=at.len()).rev() {
            if let Some(p) = self.0.get(&at[..n]) {
                return p.join(&Path(at[n..].to_vec()));
            }
        }
        fallback.join(&Path(at.to_vec()))
    }
}
