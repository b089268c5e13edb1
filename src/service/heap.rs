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
//!
//! Beside them (unless `GLIBC_TUNABLES` is set), it has the binary's allocator
//! ([`HugePages`]) ask the kernel to back each block of [`HUGE_BLOCK`] bytes and up
//! with transparent huge pages (`madvise(MADV_HUGEPAGE)`: it matters where the
//! kernel's policy is `madvise`; with `always` it changes nothing, with `never` the
//! kernel ignores it). A nonlinear Newton step allocates its tangent (22 MB at 61 x
//! 180), the reduced matrix (13 MB) and the Cholesky factor (50 MB) afresh, each
//! mapped on its own and so faulted in 4 KiB by 4 KiB; with the advice the road's
//! page faults fell to a quarter and its system time to half (README,
//! "Performance"). A command that leaves glibc's threshold to rise (`carcass
//! load`) gets its large blocks again from the heap, already faulted in, and is left
//! as it is.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicBool, Ordering};

/// Most malloc arenas (glibc's default: eight a core).
pub const ARENAS: i32 = 2;
/// Blocks of this size and above are mapped and unmapped on their own.
pub const MMAP_THRESHOLD: i32 = 256 << 10;

/// Blocks of this size and above are advised as huge-page memory: four huge pages,
/// so that the part of a block left out at its ends (it is advised from its first
/// 2 MiB boundary to its last) is at most half of it.
pub const HUGE_BLOCK: usize = 8 << 20;

/// Whether [`HugePages`] advises large blocks: set by [`tune`].
static ADVISE: AtomicBool = AtomicBool::new(false);

/// A transparent huge page on x86_64 and on aarch64 with 4 KiB base pages.
const HUGE_PAGE: usize = 2 << 20;

/// The system allocator, with blocks of [`HUGE_BLOCK`] bytes and up advised as
/// huge-page memory once [`tune`] has run (module documentation).
pub struct HugePages;

// SAFETY: every call is the system allocator's with the same arguments; the advice
// only changes how the kernel backs pages the block owns.
unsafe impl GlobalAlloc for HugePages {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let p = unsafe { System.alloc(layout) };
        advise(p, layout.size());
        p
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        let p = unsafe { System.alloc_zeroed(layout) };
        advise(p, layout.size());
        p
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let p = unsafe { System.realloc(ptr, layout, new_size) };
        advise(p, new_size);
        p
    }
}

/// Advises the whole huge pages inside the block at `p` of `size` bytes, where it
/// is [`HUGE_BLOCK`] or more and [`tune`] has run. The advice is a hint: where the
/// kernel refuses it the block is served in base pages, as without it.
fn advise(p: *mut u8, size: usize) {
    #[cfg(target_os = "linux")]
    if !p.is_null() && size >= HUGE_BLOCK && ADVISE.load(Ordering::Relaxed) {
        let start = (p as usize).next_multiple_of(HUGE_PAGE);
        let end = (p as usize + size) / HUGE_PAGE * HUGE_PAGE;
        if end > start {
            // SAFETY: the range lies inside the block just allocated; madvise reads
            // no memory and changes no contents.
            unsafe {
                libc::madvise(start as *mut libc::c_void, end - start, libc::MADV_HUGEPAGE);
            }
        }
    }
    #[cfg(not(target_os = "linux"))]
    let _ = (p, size);
}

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
        ADVISE.store(true, Ordering::Relaxed);
    }
}

#[cfg(all(test, target_os = "linux"))]
mod tests {
    use super::*;

    /// The `VmFlags` of the mapping that holds `addr` (`/proc/self/smaps`).
    fn flags_at(addr: usize) -> String {
        let smaps = std::fs::read_to_string("/proc/self/smaps").expect("smaps");
        let mut inside = false;
        for line in smaps.lines() {
            let head = line.split_whitespace().next().unwrap_or("");
            if let Some((a, b)) = head.split_once('-') {
                if let (Ok(a), Ok(b)) = (usize::from_str_radix(a, 16), usize::from_str_radix(b, 16))
                {
                    inside = (a..b).contains(&addr);
                    continue;
                }
            }
            if inside {
                if let Some(flags) = line.strip_prefix("VmFlags:") {
                    return flags.to_owned();
                }
            }
        }
        panic!("no mapping holds {addr:#x}");
    }

    /// A large block, zeroed, grown and freed through the allocator: its mapping
    /// carries the kernel's huge-page advice (`hg` in `VmFlags`, proc(5)) before and
    /// after it grows, and its contents are the system allocator's (zero where
    /// zeroed, kept by the realloc).
    #[test]
    fn a_large_block_is_advised_as_huge_pages_and_keeps_its_contents() {
        // madvise(MADV_HUGEPAGE) fails on a kernel without huge-page support; the
        // block is then served in base pages, which the rest of this test checks.
        let thp = std::path::Path::new("/sys/kernel/mm/transparent_hugepage").exists();
        if !thp {
            eprintln!("this kernel has no transparent huge pages: the advice is not checked");
        }
        ADVISE.store(true, Ordering::Relaxed);
        let a = HugePages;
        let size = 3 * HUGE_BLOCK;
        let layout = Layout::from_size_align(size, 8).expect("layout");
        // SAFETY: each block is used within its size and freed once with its layout.
        unsafe {
            let p = a.alloc_zeroed(layout);
            assert!(!p.is_null());
            let block = std::slice::from_raw_parts_mut(p, size);
            assert!(block.iter().all(|b| *b == 0));
            (block[0], block[size - 1]) = (7, 9);
            if thp {
                let flags = flags_at(p as usize + size / 2);
                assert!(flags.split_whitespace().any(|f| f == "hg"), "flags {flags}");
            }
            let grown = 4 * HUGE_BLOCK;
            let q = a.realloc(p, layout, grown);
            assert!(!q.is_null());
            let block = std::slice::from_raw_parts(q, grown);
            assert_eq!((block[0], block[size - 1]), (7, 9));
            if thp {
                let flags = flags_at(q as usize + grown - HUGE_PAGE - 1);
                assert!(flags.split_whitespace().any(|f| f == "hg"), "flags {flags}");
            }
            a.dealloc(q, Layout::from_size_align(grown, 8).expect("layout"));
        }
    }
}
