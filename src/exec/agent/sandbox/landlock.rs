//! The Landlock ruleset of an agent process, built in the parent: every file access
//! right handled (so refused unless a rule grants it), TCP binds and connects handled
//! with no rule (refused) unless the policy allows the network, and signals and
//! abstract Unix sockets scoped to the agent's own domain.

use crate::suite::plan::SandboxPlan;
use landlock::{
    ABI, Access, AccessFs, AccessNet, CompatLevel, Compatible, PathBeneath, PathFd, Ruleset,
    RulesetAttr, RulesetCreatedAttr, RulesetError, Scope,
};
use std::os::fd::OwnedFd;
use std::path::{Path, PathBuf};

/// System folders every agent may read and execute from (those that exist).
const SYSTEM: [&str; 7] = [
    "/usr", "/lib", "/lib32", "/lib64", "/libx32", "/bin", "/sbin",
];

/// Files of `/etc` the C library and interpreters read at start-up.
const ETC: [&str; 13] = [
    "/etc/ld.so.cache",
    "/etc/ld.so.conf",
    "/etc/ld.so.conf.d",
    "/etc/ld.so.preload",
    "/etc/localtime",
    "/etc/timezone",
    "/etc/nsswitch.conf",
    "/etc/passwd",
    "/etc/group",
    "/etc/host.conf",
    "/etc/mime.types",
    "/etc/python3",
    "/etc/alternatives",
];

/// Read-only pseudo-files: randomness, the process's own view, CPU counts (BLAS).
const PSEUDO: [&str; 7] = [
    "/dev/urandom",
    "/dev/random",
    "/dev/zero",
    "/proc",
    "/sys/devices/system/cpu",
    "/sys/fs/cgroup",
    "/etc/os-release",
];

/// Build the ruleset (not yet applied): `readable` files and folders (read and
/// execute), `folders` (listing only), `writable` folders (everything).
pub fn ruleset(
    abi: i32,
    policy: &SandboxPlan,
    readable: &[PathBuf],
    folders: &[PathBuf],
    writable: &[PathBuf],
) -> Result<OwnedFd, String> {
    build(ABI::from(abi), policy, readable, folders, writable)
        .map_err(|e| e.to_string())?
        .ok_or_else(|| "the kernel refused to create a Landlock ruleset".to_string())
}

fn build(
    abi: ABI,
    policy: &SandboxPlan,
    readable: &[PathBuf],
    folders: &[PathBuf],
    writable: &[PathBuf],
) -> Result<Option<OwnedFd>, RulesetError> {
    let all = AccessFs::from_all(abi);
    let read = AccessFs::from_read(abi);
    let mut r = Ruleset::default()
        .set_compatibility(CompatLevel::BestEffort)
        .handle_access(all)?;
    if !policy.network {
        r = r.handle_access(AccessNet::BindTcp | AccessNet::ConnectTcp)?;
    }
    let r = r.scope(Scope::AbstractUnixSocket | Scope::Signal)?;
    let mut c = r.create()?;
    let add = |c: landlock::RulesetCreated, p: &Path, access| -> Result<_, RulesetError> {
        match PathFd::new(p) {
            Ok(fd) => {
                let access = if std::fs::metadata(p).is_ok_and(|m| !m.is_dir()) {
                    access & AccessFs::from_file(abi)
                } else {
                    access
                };
                c.add_rule(PathBeneath::new(fd, access))
            }
            // A path that does not exist grants nothing.
            Err(_) => Ok(c),
        }
    };
    for p in SYSTEM.iter().chain(&ETC).chain(&PSEUDO) {
        c = add(c, Path::new(p), read)?;
    }
    for p in readable {
        c = add(c, p, read)?;
    }
    for p in folders {
        c = add(c, p, AccessFs::ReadDir.into())?;
    }
    let devnull = AccessFs::ReadFile | AccessFs::WriteFile | AccessFs::Truncate;
    c = add(c, Path::new("/dev/null"), devnull)?;
    for p in writable {
        c = add(c, p, all)?;
    }
    Ok(c.into())
}
