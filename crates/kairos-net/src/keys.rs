//! The run's key expressions. Setups and hellos are asked for by arm name (an arm knows no
//! run before its setup); everything after carries the run's token, so two runs on one
//! network never read each other's messages — and the world watches every run's command keys
//! to name a peer that replays another run's setup.

/// Where an arm asks for its setup: `kairos/setup/<arm name>`.
pub fn setup(arm: &str) -> String {
    format!("kairos/setup/{arm}")
}

/// Every setup key (the world's queryable).
pub const SETUPS: &str = "kairos/setup/*";

/// World → arm states.
pub fn state(token: u64, arm: usize) -> String {
    format!("kairos/{token:016x}/arm/{arm}/state")
}

/// World → arm re-timings.
pub fn retime(token: u64, arm: usize) -> String {
    format!("kairos/{token:016x}/arm/{arm}/retime")
}

/// Arm → world commands (hello, errors).
pub fn command(token: u64, arm: usize) -> String {
    format!("kairos/{token:016x}/arm/{arm}/command")
}

/// Every run's command keys (the world's subscriber: its own run's are served, any other
/// run's named as a replay).
pub const COMMANDS: &str = "kairos/*/arm/*/command";

/// The run token and arm index of a command key, if it is one.
pub fn parse_command(key: &str) -> Option<(u64, usize)> {
    let rest = key.strip_prefix("kairos/")?;
    let (token, rest) = rest.split_once('/')?;
    let arm = rest.strip_prefix("arm/")?.strip_suffix("/command")?;
    if token.len() != 16 {
        return None;
    }
    Some((u64::from_str_radix(token, 16).ok()?, arm.parse().ok()?))
}

/// The world's liveliness token.
pub fn world_alive(token: u64) -> String {
    format!("kairos/{token:016x}/alive/world")
}

/// An arm's liveliness token.
pub fn arm_alive(token: u64, arm: usize) -> String {
    format!("kairos/{token:016x}/alive/arm/{arm}")
}

/// Every arm's liveliness token of a run.
pub fn arms_alive(token: u64) -> String {
    format!("kairos/{token:016x}/alive/arm/*")
}

/// The arm index of a liveliness key.
pub fn parse_arm_alive(key: &str) -> Option<usize> {
    key.rsplit_once('/')?.1.parse().ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn command_keys_round_trip() {
        assert_eq!(parse_command(&command(0xabc, 3)), Some((0xabc, 3)));
        assert_eq!(parse_command("kairos/zz/arm/1/command"), None);
        assert_eq!(parse_arm_alive(&arm_alive(7, 12)), Some(12));
    }
}
