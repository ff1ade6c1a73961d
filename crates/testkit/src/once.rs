//! A value per key made once per test process (a bundled scene's run, say) and shared by
//! every test that reads it.

use std::collections::BTreeMap;
use std::sync::{Mutex, OnceLock};

/// Values made once per key; several tests asking for one key at once wait for the one
/// making it, and different keys are made side by side.
///
/// ```
/// use pivot_testkit::OncePerKey;
/// static SQUARES: OncePerKey<u32, u64> = OncePerKey::new();
/// assert_eq!(*SQUARES.get_or_init(7, || 49), 49);
/// assert_eq!(*SQUARES.get_or_init(7, || unreachable!()), 49); // made once
/// ```
pub struct OncePerKey<K, V: 'static> {
    made: Mutex<BTreeMap<K, &'static OnceLock<V>>>,
}

impl<K: Ord, V> OncePerKey<K, V> {
    pub const fn new() -> Self {
        Self {
            made: Mutex::new(BTreeMap::new()),
        }
    }

    /// The value of `key`, made by `make` the first time it is asked for. Each key's slot
    /// lives for the rest of the process.
    pub fn get_or_init(&self, key: K, make: impl FnOnce() -> V) -> &'static V {
        let once = *self
            .made
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner())
            .entry(key)
            .or_insert_with(|| Box::leak(Box::new(OnceLock::new())));
        once.get_or_init(make)
    }
}

impl<K: Ord, V> Default for OncePerKey<K, V> {
    fn default() -> Self {
        Self::new()
    }
}
