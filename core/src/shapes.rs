//! The one table of controller shapes (ρ, m) that hosts instantiate for
//! run-time selection: the simulator's dispatch, its CLI help and error
//! messages, the C ABI's variants (a subset, checked against it at compile
//! time) and the README's list all come from [`for_each_shape!`].
//!
//! ρ and m are storage sizes (const generics of
//! [`crate::Controller`]); the number of identification columns l is a
//! setting and needs no entry here.

/// Calls `$callback! { (ρ, N = ρ + 1: m …) … }` with every supported shape:
/// ρ ∈ 1..=4, each with every m from ρ + 1 to 16. The one definition of
/// the run-time shape table.
///
/// ```
/// macro_rules! count {
///     ($(($rho:literal, $n:literal: $($m:literal)*))*) => { 0 $($(+ { let _ = $m; 1 })*)* };
/// }
/// assert_eq!(ddfl_core::for_each_shape!(count), ddfl_core::SHAPES.len());
/// ```
#[macro_export]
macro_rules! for_each_shape {
    ($callback:ident) => {
        $callback! {
            (1, 2: 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16)
            (2, 3: 3 4 5 6 7 8 9 10 11 12 13 14 15 16)
            (3, 4: 4 5 6 7 8 9 10 11 12 13 14 15 16)
            (4, 5: 5 6 7 8 9 10 11 12 13 14 15 16)
        }
    };
}

macro_rules! shape_list {
    ($(($rho:literal, $n:literal: $($m:literal)*))*) => {
        &[$($(($rho, $m),)*)*]
    };
}

/// Every supported (ρ, m), in table order.
pub const SHAPES: &[(usize, usize)] = for_each_shape!(shape_list);

/// Whether (ρ, m) is in the shape table.
pub const fn shape_supported(rho: usize, m: usize) -> bool {
    let mut i = 0;
    while i < SHAPES.len() {
        if SHAPES[i].0 == rho && SHAPES[i].1 == m {
            return true;
        }
        i += 1;
    }
    false
}

/// The shape table in words, e.g. "rho=1: m in 2..=16; rho=2: m in
/// 3..=16; …" (contiguous runs of m are written as ranges). Used in help
/// texts and error messages; the README quotes it.
pub struct ShapeTable;

impl core::fmt::Display for ShapeTable {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let mut i = 0;
        let mut first = true;
        while i < SHAPES.len() {
            let rho = SHAPES[i].0;
            if !first {
                f.write_str("; ")?;
            }
            first = false;
            write!(f, "rho={rho}: m in ")?;
            let mut first_run = true;
            while i < SHAPES.len() && SHAPES[i].0 == rho {
                let start = SHAPES[i].1;
                let mut end = start;
                while i + 1 < SHAPES.len() && SHAPES[i + 1].0 == rho && SHAPES[i + 1].1 == end + 1 {
                    i += 1;
                    end += 1;
                }
                if !first_run {
                    f.write_str(", ")?;
                }
                first_run = false;
                if end > start {
                    write!(f, "{start}..={end}")?;
                } else {
                    write!(f, "{start}")?;
                }
                i += 1;
            }
        }
        f.write_str(" (f32 and f64; any l >= 2 rho + 2)")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_is_every_m_from_rho_plus_1_to_16() {
        for rho in 1..=4 {
            for m in 1..=20 {
                assert_eq!(shape_supported(rho, m), m > rho && m <= 16, "({rho}, {m})");
            }
        }
        assert!(!shape_supported(5, 6) && !shape_supported(0, 2));
        assert_eq!(
            ShapeTable.to_string(),
            "rho=1: m in 2..=16; rho=2: m in 3..=16; rho=3: m in 4..=16; rho=4: m in 5..=16 \
             (f32 and f64; any l >= 2 rho + 2)"
        );
    }
}
