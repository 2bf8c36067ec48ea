//! Names of sensor sets as the tools print them.

/// The name of sensor `index` (0-based): `l1` .. `l8`, as the CSV columns and every table name
/// it.
pub fn sensor_name(index: usize) -> String {
    format!("l{}", index + 1)
}

/// `l1,l4` style names of the sensors whose bit is set in `mask` (bit i-1 for li); `-` for
/// none: the core's [`estimator_core::SensorSet`] as it displays.
pub fn sensor_names(mask: u8) -> String {
    estimator_core::SensorSet::from_bits(mask).to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_in_sensor_order() {
        assert_eq!(sensor_name(0), "l1");
        assert_eq!(sensor_names(0), "-");
        assert_eq!(sensor_names(0b1001), "l1,l4");
        assert_eq!(sensor_names(0xff), "l1,l2,l3,l4,l5,l6,l7,l8");
    }
}
