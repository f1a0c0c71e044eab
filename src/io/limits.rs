//! Bounded resources: the one memory budget the whole library checks sizes
//! against before it allocates, and the one way input files are opened.
//!
//! # The memory budget
//! Every size that comes from input — a film's resolution, an image's data
//! window, a mesh file, the patches a radiosity parameter implies — is
//! turned into bytes and checked by [`check_memory`] *before* the
//! allocation, so that a hostile or mistyped input is refused with a
//! message instead of aborting the process ("memory allocation of N bytes
//! failed"). The budget is the smallest of
//!
//! - the machine's available memory (Linux `MemAvailable`, /proc/meminfo);
//! - the process's own address-space limit (`RLIMIT_AS`, `ulimit -v`, the
//!   soft limit in /proc/self/limits) less the address space the process
//!   already maps (`VmSize`, /proc/self/status): `RLIMIT_AS` counts mapped
//!   address space, not resident memory;
//! - the memory limit of the process's cgroup and of every cgroup above it
//!   (v2: `memory.max` − `memory.current`; v1: `memory.limit_in_bytes` −
//!   `memory.usage_in_bytes`), as containers and `systemd-run -p
//!   MemoryMax=` set it;
//!
//! unless `--memory-limit SIZE` ([`set_memory_limit`]) gives it outright
//! (for a machine whose MemAvailable ignores swap, or to test). Whatever is
//! unknown (not Linux) is no limit. The budget is read when a check is made,
//! so it sees the memory of that moment.
//!
//! # Input files
//! [`open_input`] is the one way a file named by input is opened: anything
//! but a regular file (a directory, `/dev/zero`, a FIFO, a socket) is
//! refused by kind, before a byte is read, and a regular file's size is
//! known before it is read whole ([`read_input`]: checked against the
//! budget and the caller's own limit). So no input reads without bound.

use std::fs::File;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// `--memory-limit` in bytes (0: none given).
static MEMORY_LIMIT: AtomicU64 = AtomicU64::new(0);

/// cgroup and rlimit values at or above this mean "no limit" (v1 writes
/// 2⁶³ − 4096 for unlimited).
const UNLIMITED: u64 = 1 << 62;

/// Sets the budget outright (`--memory-limit`), or back to the machine's
/// and process's limits with `None`.
pub fn set_memory_limit(bytes: Option<u64>) {
    MEMORY_LIMIT.store(bytes.unwrap_or(0), Ordering::SeqCst);
}

/// Where the budget comes from (named in messages).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BudgetSource {
    /// `--memory-limit`.
    Flag,
    /// MemAvailable.
    Available,
    /// RLIMIT_AS less VmSize.
    AddressSpace,
    /// A cgroup's memory limit less its usage.
    Cgroup,
}

impl BudgetSource {
    fn describe(self) -> &'static str {
        match self {
            BudgetSource::Flag => "--memory-limit",
            BudgetSource::Available => "the machine's available memory",
            BudgetSource::AddressSpace => {
                "the process's address-space limit (ulimit -v) less the address space already mapped"
            }
            BudgetSource::Cgroup => "the cgroup memory limit less the memory already used",
        }
    }
}

/// The memory that may be allocated, and which limit decided it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Budget {
    /// Bytes.
    pub bytes: u64,
    /// The limit that is the smallest.
    pub source: BudgetSource,
}

/// The budget now (see the module documentation); `None` when nothing is
/// known.
pub fn memory_budget() -> Option<Budget> {
    let flag = MEMORY_LIMIT.load(Ordering::SeqCst);
    if flag > 0 {
        return Some(Budget { bytes: flag, source: BudgetSource::Flag });
    }
    let read = |path: &str| std::fs::read_to_string(path).ok();
    let available = read("/proc/meminfo").and_then(|t| mem_available(&t));
    let address_space = match (read("/proc/self/limits"), read("/proc/self/status")) {
        (Some(limits), Some(status)) => {
            address_space_limit(&limits).map(|limit| limit.saturating_sub(vm_size(&status).unwrap_or(0)))
        }
        _ => None,
    };
    let cgroup = read("/proc/self/cgroup").and_then(|t| cgroup_headroom(&t, Path::new("/sys/fs/cgroup")));
    smallest(&[
        (available, BudgetSource::Available),
        (address_space, BudgetSource::AddressSpace),
        (cgroup, BudgetSource::Cgroup),
    ])
}

/// The smallest of the known limits.
fn smallest(limits: &[(Option<u64>, BudgetSource)]) -> Option<Budget> {
    limits.iter().filter_map(|&(bytes, source)| bytes.map(|bytes| Budget { bytes, source })).min_by_key(|b| b.bytes)
}

/// Refuses `bytes` for `what` when they exceed the budget: "WHAT needs
/// about 2.5 GiB of memory, but the memory budget is 1.9 GiB (SOURCE)".
pub fn check_memory(what: &str, bytes: u64) -> Result<(), String> {
    check_against(what, bytes, memory_budget())
}

/// [`check_memory`] against a given budget.
pub fn check_against(what: &str, bytes: u64, budget: Option<Budget>) -> Result<(), String> {
    match budget {
        Some(budget) if bytes > budget.bytes => {
            let source = match budget.source {
                BudgetSource::Flag => " (--memory-limit)".to_string(),
                other => format!(": {} (--memory-limit sets another)", other.describe()),
            };
            Err(format!(
                "{what} needs about {} of memory, but the memory budget is {}{source}",
                format_size(bytes),
                format_size(budget.bytes)
            ))
        }
        _ => Ok(()),
    }
}

/// Bytes for messages: "512.0 MiB", "2.5 GiB", "312 bytes".
pub fn format_size(bytes: u64) -> String {
    const MIB: f64 = (1u64 << 20) as f64;
    match bytes {
        b if b >= 1 << 30 => format!("{:.1} GiB", b as f64 / (MIB * 1024.0)),
        b if b >= 1 << 20 => format!("{:.1} MiB", b as f64 / MIB),
        b => format!("{b} bytes"),
    }
}

/// `--memory-limit`'s SIZE: bytes, or a number with a binary suffix K, M,
/// G or T (optionally followed by `B` or `iB`: `512M`, `2G`, `1.5GiB`).
pub fn parse_size(text: &str) -> Result<u64, String> {
    let t = text.trim();
    let digits = t.find(|c: char| !(c.is_ascii_digit() || c == '.')).unwrap_or(t.len());
    let (number, suffix) = t.split_at(digits);
    let shift = match suffix.trim().to_ascii_lowercase().as_str() {
        "" | "b" => 0,
        "k" | "kb" | "kib" => 10,
        "m" | "mb" | "mib" => 20,
        "g" | "gb" | "gib" => 30,
        "t" | "tb" | "tib" => 40,
        _ => return Err(format!("expected a size like 512M, 2G or a number of bytes, got '{text}'")),
    };
    let value: f64 = number.parse().map_err(|_| format!("expected a size like 512M, 2G or bytes, got '{text}'"))?;
    let bytes = value * (1u64 << shift) as f64;
    if !(bytes >= 1.0 && bytes < UNLIMITED as f64) {
        return Err(format!("the size must be at least 1 byte and below 4 EiB, got '{text}'"));
    }
    Ok(bytes as u64)
}

/// MemAvailable of /proc/meminfo, in bytes.
fn mem_available(meminfo: &str) -> Option<u64> {
    kib_field(meminfo, "MemAvailable:")
}

/// VmSize of /proc/self/status, in bytes.
fn vm_size(status: &str) -> Option<u64> {
    kib_field(status, "VmSize:")
}

/// A `Name:   123 kB` line, in bytes.
fn kib_field(text: &str, name: &str) -> Option<u64> {
    let line = text.lines().find(|l| l.starts_with(name))?;
    let kib: u64 = line[name.len()..].split_whitespace().next()?.parse().ok()?;
    Some(kib.saturating_mul(1024))
}

/// The soft "Max address space" of /proc/self/limits (None: unlimited).
fn address_space_limit(limits: &str) -> Option<u64> {
    let line = limits.lines().find(|l| l.starts_with("Max address space"))?;
    let soft = line["Max address space".len()..].split_whitespace().next()?;
    soft.parse::<u64>().ok().filter(|&b| b < UNLIMITED)
}

/// The smallest limit − usage of the process's cgroups (v2 and v1 memory
/// controller), from /proc/self/cgroup's text and the cgroup mount `root`.
/// A cgroup's path is searched with its ancestors up to the mount's root
/// (in a container the listed path may not exist inside the namespace's
/// mount, whose root is then the container's cgroup).
fn cgroup_headroom(proc_cgroup: &str, root: &Path) -> Option<u64> {
    let mut best: Option<u64> = None;
    for line in proc_cgroup.lines() {
        let mut fields = line.splitn(3, ':');
        let (_, controllers, path) = (fields.next(), fields.next()?, fields.next()?);
        let (mount, limit_file, usage_file) = match controllers {
            "" => (root.to_path_buf(), "memory.max", "memory.current"),
            c if c.split(',').any(|c| c == "memory") => {
                (root.join("memory"), "memory.limit_in_bytes", "memory.usage_in_bytes")
            }
            _ => continue,
        };
        let mut dir: PathBuf = mount.join(path.trim_start_matches('/'));
        loop {
            let value = |file: &str| std::fs::read_to_string(dir.join(file)).ok()?.trim().parse::<u64>().ok();
            if let (Some(limit), Some(usage)) = (value(limit_file), value(usage_file)) {
                if limit < UNLIMITED {
                    let headroom = limit.saturating_sub(usage);
                    best = Some(best.map_or(headroom, |b| b.min(headroom)));
                }
            }
            if dir == mount || !dir.pop() || !dir.starts_with(&mount) {
                break;
            }
        }
    }
    best
}

/// Opens the input file `path`: a regular file (symbolic links followed),
/// else an error naming what it is ("is a directory", "is a named pipe
/// (FIFO)", "is a character device such as /dev/zero", ...). Returns the
/// file and its size in bytes. Errors are messages without the path (the
/// caller names the file and the scene line).
pub fn open_input(path: &Path) -> Result<(File, u64), String> {
    let kind = |meta: &std::fs::Metadata| -> Result<u64, String> {
        use std::os::unix::fs::FileTypeExt;
        let t = meta.file_type();
        let what = if t.is_file() {
            return Ok(meta.len());
        } else if t.is_dir() {
            "a directory"
        } else if t.is_fifo() {
            "a named pipe (FIFO)"
        } else if t.is_char_device() {
            "a character device (such as /dev/zero)"
        } else if t.is_block_device() {
            "a block device"
        } else if t.is_socket() {
            "a socket"
        } else {
            "not a regular file"
        };
        Err(format!("it is {what}, not a regular file"))
    };
    // Checked before opening (opening a FIFO blocks until a writer comes)
    // and again on the opened file (the path may have changed between).
    kind(&std::fs::metadata(path).map_err(|e| e.to_string())?)?;
    let file = File::open(path).map_err(|e| e.to_string())?;
    let size = kind(&file.metadata().map_err(|e| e.to_string())?)?;
    Ok((file, size))
}

/// The whole content of the regular file `path` ([`open_input`]), refused
/// when larger than `max_bytes` (the format's own limit, if any) or than
/// the memory budget; never reads more than the size it had when opened.
pub fn read_input(path: &Path, max_bytes: Option<u64>) -> Result<Vec<u8>, String> {
    let (file, size) = open_input(path)?;
    if let Some(max) = max_bytes.filter(|&max| size > max) {
        return Err(format!("the file is too large ({size} bytes; the limit is {})", format_size(max)));
    }
    check_memory("reading the file", size)?;
    let mut bytes = Vec::with_capacity(size as usize);
    file.take(size).read_to_end(&mut bytes).map_err(|e| e.to_string())?;
    Ok(bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_parse_with_binary_suffixes() {
        assert_eq!(parse_size("123"), Ok(123));
        assert_eq!(parse_size("512M"), Ok(512 << 20));
        assert_eq!(parse_size("2G"), Ok(2 << 30));
        assert_eq!(parse_size("2g"), Ok(2 << 30));
        assert_eq!(parse_size("1.5GiB"), Ok(3 << 29));
        assert_eq!(parse_size("4k"), Ok(4096));
        assert_eq!(parse_size("1T"), Ok(1 << 40));
        assert_eq!(parse_size(" 64 MB "), Ok(64 << 20));
        for bad in ["", "G", "-1G", "0", "1.2.3M", "2X", "nan", "1e9", "99999999T"] {
            assert!(parse_size(bad).is_err(), "{bad} parsed");
        }
    }

    #[test]
    fn proc_files_parse() {
        let meminfo = "MemTotal:       24589056 kB\nMemFree:         1000 kB\nMemAvailable:   20000000 kB\n";
        assert_eq!(mem_available(meminfo), Some(20000000 * 1024));
        assert_eq!(mem_available("MemTotal: 5 kB\n"), None);
        let limits = "Limit                     Soft Limit           Hard Limit           Units     \n\
                      Max stack size            8388608              unlimited            bytes     \n\
                      Max address space         2048000000           unlimited            bytes     \n";
        assert_eq!(address_space_limit(limits), Some(2048000000));
        let unlimited = limits.replace("2048000000", "unlimited ");
        assert_eq!(address_space_limit(&unlimited), None);
        let status = "Name:\tpenumbra\nVmPeak:\t  200000 kB\nVmSize:\t  150000 kB\nVmRSS:\t 1000 kB\n";
        assert_eq!(vm_size(status), Some(150000 * 1024));
    }

    #[test]
    fn cgroup_limits_are_read_up_the_hierarchy() {
        let root = tempfile::tempdir().unwrap();
        let write = |rel: &str, text: &str| {
            let p = root.path().join(rel);
            std::fs::create_dir_all(p.parent().unwrap()).unwrap();
            std::fs::write(p, text).unwrap();
        };
        // v2: the process's cgroup is unlimited, its parent limits it.
        write("user.slice/app/memory.max", "max\n");
        write("user.slice/app/memory.current", "1000\n");
        write("user.slice/memory.max", "1000000\n");
        write("user.slice/memory.current", "250000\n");
        assert_eq!(cgroup_headroom("0::/user.slice/app\n", root.path()), Some(750000));
        // v1: the listed path is missing inside the namespace; the mount's
        // root holds the container's limit.
        write("memory/memory.limit_in_bytes", "4000000\n");
        write("memory/memory.usage_in_bytes", "1000000\n");
        assert_eq!(cgroup_headroom("4:memory:/process_api/abc\n3:cpuset:/\n", root.path()), Some(3000000));
        // v1's "unlimited" and no memory controller: no limit.
        write("memory/memory.limit_in_bytes", "9223372036854771712\n");
        assert_eq!(cgroup_headroom("4:memory:/\n", root.path()), None);
        assert_eq!(cgroup_headroom("3:cpuset:/\n", root.path()), None);
    }

    #[test]
    fn the_smallest_limit_decides_and_is_named() {
        let budget = smallest(&[
            (Some(8 << 30), BudgetSource::Available),
            (Some(2 << 30), BudgetSource::AddressSpace),
            (None, BudgetSource::Cgroup),
        ])
        .unwrap();
        assert_eq!(budget, Budget { bytes: 2 << 30, source: BudgetSource::AddressSpace });
        let message = check_against("a 4096×4096 film", 3 << 30, Some(budget)).unwrap_err();
        assert!(message.contains("a 4096×4096 film needs about 3.0 GiB") && message.contains("2.0 GiB"), "{message}");
        assert!(message.contains("ulimit -v"), "{message}");
        assert!(check_against("x", 2 << 30, Some(budget)).is_ok());
        assert!(check_against("x", u64::MAX, None).is_ok());
        assert_eq!(smallest(&[(None, BudgetSource::Available)]), None);
    }

    #[test]
    fn only_regular_files_are_opened() {
        let dir = tempfile::tempdir().unwrap();
        let message = open_input(dir.path()).unwrap_err();
        assert!(message.contains("a directory"), "{message}");
        let message = read_input(Path::new("/dev/zero"), None).unwrap_err();
        assert!(message.contains("character device"), "{message}");
        let file = dir.path().join("a.txt");
        std::fs::write(&file, b"hello").unwrap();
        assert_eq!(read_input(&file, Some(5)).unwrap(), b"hello");
        assert!(read_input(&file, Some(4)).unwrap_err().contains("too large"));
        assert!(open_input(&dir.path().join("missing")).is_err());
    }
}
