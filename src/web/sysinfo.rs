//! The topside computer as BlueOS's system-information service reports it,
//! which Cockpit polls once a second once the first answers came: each
//! CPU's load and clock, the temperature sensors, the network interfaces'
//! counters. Read from Linux's `/proc` and `/sys`; on a system without
//! them, empty lists (Cockpit then shows nothing, and keeps polling
//! quietly).
//!
//! In: `/proc/stat`, `/proc/cpuinfo`, `/proc/net/dev`,
//! `/sys/class/thermal/thermal_zone*`. Out: the JSON lists.

use std::sync::Mutex;

use serde_json::{json, Value};

/// One CPU's time counters from a `/proc/stat` line: (idle, total), in ticks.
fn cpu_ticks(line: &str) -> Option<(String, u64, u64)> {
    let mut f = line.split_whitespace();
    let name = f.next().filter(|n| n.starts_with("cpu") && n.len() > 3)?;
    let v: Vec<u64> = f.filter_map(|x| x.parse().ok()).collect();
    if v.len() < 4 {
        return None;
    }
    // user nice system idle iowait irq softirq steal (guest is in user).
    let idle = v[3] + v.get(4).copied().unwrap_or(0);
    let total = v.iter().take(8).sum();
    Some((name.to_string(), idle, total))
}

/// Every CPU's counters in `/proc/stat`'s text.
pub fn parse_stat(text: &str) -> Vec<(String, u64, u64)> {
    text.lines().filter_map(cpu_ticks).collect()
}

/// Each processor's clock in `/proc/cpuinfo`'s text, MHz.
pub fn parse_mhz(text: &str) -> Vec<f64> {
    text.lines()
        .filter(|l| l.starts_with("cpu MHz"))
        .filter_map(|l| l.split(':').nth(1)?.trim().parse().ok())
        .collect()
}

/// Each interface in `/proc/net/dev`'s text: name and its counters.
pub fn parse_net_dev(text: &str) -> Vec<Value> {
    text.lines()
        .skip(2)
        .filter_map(|l| {
            let (name, rest) = l.split_once(':')?;
            let v: Vec<u64> = rest
                .split_whitespace()
                .filter_map(|x| x.parse().ok())
                .collect();
            if v.len() < 16 {
                return None;
            }
            Some(json!({
                "name": name.trim(),
                "description": "",
                "mac": "",
                "ips": [],
                "is_loopback": name.trim() == "lo",
                "received_B": 0,
                "total_received_B": v[0],
                "transmitted_B": 0,
                "total_transmitted_B": v[8],
                "packets_received": v[1],
                "total_packets_received": v[1],
                "packets_transmitted": v[9],
                "total_packets_transmitted": v[9],
                "errors_on_received": v[2],
                "total_errors_on_received": v[2],
                "errors_on_transmitted": v[10],
                "total_errors_on_transmitted": v[10],
            }))
        })
        .collect()
}

/// The CPUs' loads between two looks (the first look: since boot).
#[derive(Default)]
pub struct CpuLoad {
    last: Mutex<Vec<(String, u64, u64)>>,
}

impl CpuLoad {
    /// `[{"name","usage","frequency"}]`: usage in % since the last call,
    /// frequency in MHz.
    pub fn report(&self) -> Value {
        let now = std::fs::read_to_string("/proc/stat")
            .map(|t| parse_stat(&t))
            .unwrap_or_default();
        let mhz = std::fs::read_to_string("/proc/cpuinfo")
            .map(|t| parse_mhz(&t))
            .unwrap_or_default();
        let mut last = self.last.lock().unwrap_or_else(|e| e.into_inner());
        let out = now
            .iter()
            .enumerate()
            .map(|(i, (name, idle, total))| {
                let (pi, pt) = last
                    .iter()
                    .find(|(n, _, _)| n == name)
                    .map_or((0, 0), |(_, i, t)| (*i, *t));
                let dt = total.saturating_sub(pt);
                let busy = dt.saturating_sub(idle.saturating_sub(pi));
                let usage = if dt == 0 {
                    0.0
                } else {
                    100.0 * busy as f64 / dt as f64
                };
                json!({
                    "name": name,
                    "usage": (usage * 10.0).round() / 10.0,
                    "frequency": mhz.get(i).copied().unwrap_or(0.0).round() as u64,
                    "vendor_id": "",
                    "brand": "",
                })
            })
            .collect();
        *last = now;
        Value::Array(out)
    }
}

/// `[{"name","temperature","maximum_temperature","critical_temperature"}]`
/// from the kernel's thermal zones, °C.
pub fn temperatures() -> Value {
    let mut out = Vec::new();
    let Ok(dir) = std::fs::read_dir("/sys/class/thermal") else {
        return Value::Array(out);
    };
    let mut zones: Vec<_> = dir
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| {
            p.file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| n.starts_with("thermal_zone"))
        })
        .collect();
    zones.sort();
    for z in zones {
        let read = |f: &str| std::fs::read_to_string(z.join(f)).ok();
        let Some(milli) = read("temp").and_then(|t| t.trim().parse::<f64>().ok()) else {
            continue;
        };
        let name = read("type").map_or_else(String::new, |t| t.trim().to_string());
        out.push(json!({
            "name": name,
            "temperature": milli / 1000.0,
            "maximum_temperature": milli / 1000.0,
            "critical_temperature": Value::Null,
        }));
    }
    Value::Array(out)
}

/// The network interfaces, from `/proc/net/dev`.
pub fn networks() -> Value {
    Value::Array(
        std::fs::read_to_string("/proc/net/dev")
            .map(|t| parse_net_dev(&t))
            .unwrap_or_default(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn proc_files_are_read_as_linux_writes_them() {
        let stat = "cpu  100 0 50 800 50 0 0 0 0 0\ncpu0 60 0 20 400 20 0 0 0 0 0\ncpu1 40 0 30 400 30 0 0 0 0 0\nintr 1 2\n";
        assert_eq!(
            parse_stat(stat),
            vec![("cpu0".into(), 420, 500), ("cpu1".into(), 430, 500)]
        );
        let info = "processor\t: 0\ncpu MHz\t\t: 2995.123\nprocessor\t: 1\ncpu MHz\t\t: 800.000\n";
        assert_eq!(parse_mhz(info), vec![2995.123, 800.0]);
        let dev = "Inter-|   Receive                            |  Transmit\n face |bytes    packets errs drop fifo frame compressed multicast|bytes    packets errs drop fifo colls carrier compressed\n    lo: 1000 10 0 0 0 0 0 0 2000 20 1 0 0 0 0 0\n  eth0: 5 6 7 0 0 0 0 0 8 9 10 0 0 0 0 0\n";
        let n = parse_net_dev(dev);
        assert_eq!(n.len(), 2);
        assert_eq!(n[1]["name"], "eth0");
        assert_eq!(n[1]["total_received_B"], 5);
        assert_eq!(n[1]["total_transmitted_B"], 8);
        assert_eq!(n[0]["is_loopback"], true);
    }

    #[test]
    fn cpu_load_is_between_looks() {
        let c = CpuLoad::default();
        let first = c.report();
        let again = c.report();
        for r in [first, again] {
            for cpu in r.as_array().unwrap() {
                let u = cpu["usage"].as_f64().unwrap();
                assert!((0.0..=100.0).contains(&u), "{cpu}");
            }
        }
    }
}
