//! The allocator's settings for a long-running server, chosen on measurements
//! (`scripts/memory-churn.py`; README, "Memory").
//!
//! glibc's defaults suit a short process, not a server whose caches fill and evict
//! for days: it keeps up to eight arenas a core, one per thread that allocated
//! (tokio's blocking pool and the compute slots are many threads), and each keeps the
//! memory freed in it; and its mmap threshold rises, after the first large block is
//! freed, up to 32 MiB, so that the banded matrices and factors of a solve (a few MiB
//! each) come from the arenas and leave holes there when evicted, instead of being
//! mapped and given back whole. So the server sets, before any thread starts:
//!
//! - [`ARENAS`] arenas at most (`M_ARENA_MAX`);
//! - a fixed mmap threshold of [`MMAP_THRESHOLD`] bytes (`M_MMAP_THRESHOLD`): every
//!   block from there up is mapped on its own and unmapped when freed.
//!
//! Either is left as it is when its glibc variable (`MALLOC_ARENA_MAX`,
//! `MALLOC_MMAP_THRESHOLD_`) or `GLIBC_TUNABLES` is set, so an operator can tune or
//! measure them.

/// Most malloc arenas (glibc's default: eight a core).
pub const ARENAS: i32 = 2;
/// Blocks of this size and above are mapped and unmapped on their own.
pub const MMAP_THRESHOLD: i32 = 256 << 10;

/// Applies the settings above; call before the runtime starts its threads.
pub fn tune() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        let set = |name: &str| std::env::var_os(name).is_some();
        if set("GLIBC_TUNABLES") {
            return;
        }
        // SAFETY: mallopt only changes the allocator's parameters; it is called
        // before any other thread exists.
        unsafe {
            if !set("MALLOC_ARENA_MAX") {
                libc::mallopt(libc::M_ARENA_MAX, ARENAS);
            }
            if !set("MALLOC_MMAP_THRESHOLD_") {
                libc::mallopt(libc::M_MMAP_THRESHOLD, MMAP_THRESHOLD);
            }
        }
    }
}
