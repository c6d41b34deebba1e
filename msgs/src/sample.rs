//! Deterministic sample values for every field of a message, from a seed.
//!
//! The same rule is implemented in Python (`tests/python/msg_samples.py`), so
//! a message filled by one side can be checked field by field by the other:
//! - field k (1-based) of a struct gets seed `child_seed(seed, k)`;
//! - a sequence has two elements with seeds `child_seed(seed, 101)` and
//!   `child_seed(seed, 102)`; a fixed array of N elements `child_seed(seed, 101 + i)`;
//! - integers: `seed` reduced to the type's range (`% 100` for int8, `% 200`
//!   for uint8, `% 30000` for int16, `% 60000` for uint16, as is otherwise);
//! - floats `(seed % 1000) + 0.25` (exact in float32); bools `seed % 2 == 1`;
//!   strings `"s{seed}"`.

/// Largest seed plus one; seeds stay below it so every integer type holds them.
pub const SEED_MODULUS: u64 = 1_000_003;

/// The seed of child `k` of a value with seed `seed`.
pub fn child_seed(seed: u64, k: u64) -> u64 {
    (seed.wrapping_mul(31).wrapping_add(k)) % SEED_MODULUS
}

/// A deterministic value of every field, from a seed.
pub trait Sample {
    /// The sample value for `seed`.
    fn sample(seed: u64) -> Self;
}

macro_rules! int_sample {
    ($($t:ty => $m:expr),*) => {
        $( impl Sample for $t {
            #[allow(clippy::cast_possible_truncation, clippy::cast_possible_wrap)]
            fn sample(seed: u64) -> Self { (seed % $m) as $t }
        } )*
    };
}

int_sample!(i8 => 100, u8 => 200, i16 => 30_000, u16 => 60_000,
            i32 => SEED_MODULUS, u32 => SEED_MODULUS, i64 => SEED_MODULUS, u64 => SEED_MODULUS);

impl Sample for f32 {
    #[allow(clippy::cast_precision_loss)]
    fn sample(seed: u64) -> Self {
        (seed % 1000) as f32 + 0.25
    }
}

impl Sample for f64 {
    #[allow(clippy::cast_precision_loss)]
    fn sample(seed: u64) -> Self {
        (seed % 1000) as f64 + 0.25
    }
}

impl Sample for bool {
    fn sample(seed: u64) -> Self {
        seed % 2 == 1
    }
}

impl Sample for String {
    fn sample(seed: u64) -> Self {
        format!("s{seed}")
    }
}

impl<T: Sample> Sample for Vec<T> {
    fn sample(seed: u64) -> Self {
        vec![
            T::sample(child_seed(seed, 101)),
            T::sample(child_seed(seed, 102)),
        ]
    }
}

impl<T: Sample, const N: usize> Sample for [T; N] {
    fn sample(seed: u64) -> Self {
        std::array::from_fn(|i| T::sample(child_seed(seed, 101 + i as u64)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hand_worked_values() {
        assert_eq!(child_seed(1, 1), 32);
        assert_eq!(u8::sample(450), 50);
        assert_eq!(i8::sample(450), 50);
        assert_eq!(f32::sample(1234), 234.25);
        assert_eq!(Vec::<u32>::sample(1), vec![132, 133]);
        assert_eq!(<[u32; 3]>::sample(1), [132, 133, 134]);
        assert_eq!(String::sample(7), "s7");
    }
}
