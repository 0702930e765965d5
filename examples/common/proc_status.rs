//! A field of /proc/self/status in kB (Linux), for the memory examples.

/// The value of `field` (e.g. `"VmHWM:"`) in /proc/self/status [kB].
pub fn status_kib(field: &str) -> u64 {
    let s = std::fs::read_to_string("/proc/self/status").expect("/proc/self/status (Linux)");
    let line = s
        .lines()
        .find(|l| l.starts_with(field))
        .expect("field in /proc/self/status");
    line[field.len()..]
        .trim()
        .trim_end_matches("kB")
        .trim()
        .parse()
        .expect("a number of kB")
}
