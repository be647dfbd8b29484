//! The network guard: DDS discovers peers by multicast, so every participant this crate starts
//! (a node, a test, a benchmark) first checks that it runs in a network namespace without a
//! default route, as `scripts/netns-run.sh` makes one.

use std::fs;

/// What the guard found: a default route means DDS traffic could leave the machine.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum GuardError {
    /// The namespace has an IPv4 or IPv6 default route.
    #[error("this network namespace has a default route ({route}); DDS multicast could leave the machine: run inside scripts/netns-run.sh (a private namespace with no route out), or pass --network robot to `rung node` on a real robot network")]
    DefaultRoute {
        /// The route found, as `IPv4 on eth0 via 010200C0` (gateway in the kernel's hex).
        route: String,
    },
    /// The IPv4 routing table cannot be read, so the guard cannot tell.
    #[error("cannot read {path} ({message}) to check for a default route; run inside scripts/netns-run.sh")]
    Unreadable {
        /// The file (`/proc/net/route`).
        path: &'static str,
        /// The operating system's error.
        message: String,
    },
}

/// The first IPv4 default route in `/proc/net/route` text (destination and mask 0), as
/// `iface via gateway-hex`.
fn ipv4_default(table: &str) -> Option<String> {
    table.lines().skip(1).find_map(|line| {
        let f: Vec<&str> = line.split_whitespace().collect();
        (f.len() >= 8 && f[1] == "00000000" && f[7] == "00000000").then(|| format!("IPv4 on {} via {}", f[0], f[2]))
    })
}

/// The first usable IPv6 default route in `/proc/net/ipv6_route` text (`::/0` without the
/// reject flag, which the kernel keeps on `lo` in every namespace).
fn ipv6_default(table: &str) -> Option<String> {
    const RTF_REJECT: u32 = 0x0200;
    table.lines().find_map(|line| {
        let f: Vec<&str> = line.split_whitespace().collect();
        let flags = f.get(8).and_then(|x| u32::from_str_radix(x, 16).ok())?;
        (f.len() >= 10 && f[0].bytes().all(|b| b == b'0') && f[1] == "00" && flags & RTF_REJECT == 0)
            .then(|| format!("IPv6 on {}", f[9]))
    })
}

/// Refuses (with the reason) when this process's network namespace has a default route.
///
/// ```no_run
/// rung_ros::ensure_private_network().expect("run me inside scripts/netns-run.sh");
/// ```
pub fn ensure_private_network() -> Result<(), GuardError> {
    let read = |path: &'static str| {
        fs::read_to_string(path).map_err(|e| GuardError::Unreadable { path, message: e.to_string() })
    };
    let v4 = read("/proc/net/route")?;
    // A kernel without IPv6 has no table: no IPv6 route either.
    let v6 = fs::read_to_string("/proc/net/ipv6_route").unwrap_or_default();
    match ipv4_default(&v4).or_else(|| ipv6_default(&v6)) {
        Some(route) => Err(GuardError::DefaultRoute { route }),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const HOST_V4: &str = "Iface\tDestination\tGateway \tFlags\tRefCnt\tUse\tMetric\tMask\t\tMTU\tWindow\tIRTT\n\
        eth0\t00000000\t010200C0\t0003\t0\t0\t0\t00000000\t0\t0\t0\n\
        eth0\t000200C0\t00000000\t0001\t0\t0\t0\t00FFFFFF\t0\t0\t0\n";
    const PRIVATE_V4: &str = "Iface\tDestination\tGateway \tFlags\tRefCnt\tUse\tMetric\tMask\t\tMTU\tWindow\tIRTT\n\
        veth0\t00004D0A\t00000000\t0001\t0\t0\t0\t00FFFFFF\t0\t0\t0\n\
        veth0\t000000E0\t00000000\t0001\t0\t0\t0\t000000F0\t0\t0\t0\n";
    const LO_REJECT_V6: &str = "00000000000000000000000000000000 00 00000000000000000000000000000000 00 00000000000000000000000000000000 ffffffff 00000001 00000000 00200200       lo\n";
    const HOST_V6: &str = "00000000000000000000000000000000 00 00000000000000000000000000000000 00 fd000000000000000000000000000001 00000400 00000003 00000000 00000003     eth0\n";

    #[test]
    fn a_default_route_is_found_and_a_private_namespace_passes() {
        assert_eq!(ipv4_default(HOST_V4).as_deref(), Some("IPv4 on eth0 via 010200C0"));
        assert_eq!(ipv4_default(PRIVATE_V4), None);
        assert_eq!(ipv6_default(LO_REJECT_V6), None);
        assert_eq!(ipv6_default(HOST_V6).as_deref(), Some("IPv6 on eth0"));
    }
}
