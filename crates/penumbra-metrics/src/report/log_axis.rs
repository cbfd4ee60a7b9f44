//! A logarithmic chart axis over whole decades, and its ticks.

/// Axes this many decades long or shorter also get ticks at 2 and 5 times each decade.
const SHORT_DECADES: i32 = 2;

/// A tick at `mantissa · 10^exponent`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) struct Tick {
    pub mantissa: u8,
    pub exponent: i32,
}

impl Tick {
    pub fn value(self) -> f64 {
        f64::from(self.mantissa) * 10f64.powi(self.exponent)
    }

    pub fn is_decade(self) -> bool {
        self.mantissa == 1
    }

    /// Written from the digits, not the float (so 10⁻³ reads `0.001`, not `0.0010000000000000002`):
    /// plain decimals from 0.0001 to 100 000, `2e-6`-style beyond.
    pub fn label(self) -> String {
        let m = self.mantissa;
        match self.exponent {
            e @ 0..=5 => format!("{m}{}", "0".repeat(e as usize)),
            e @ -4..=-1 => format!("0.{}{m}", "0".repeat((-e - 1) as usize)),
            e => format!("{m}e{e}"),
        }
    }
}

/// The decades 10^`lo` to 10^`hi` (`lo` < `hi`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) struct LogAxis {
    pub lo: i32,
    pub hi: i32,
}

impl LogAxis {
    /// The fewest whole decades (at least one) that hold every value; values must be positive
    /// and finite (the caller clamps them to a floor first), and `None` when there are none.
    pub fn covering(values: impl IntoIterator<Item = f64>) -> Option<LogAxis> {
        let (mut min, mut max) = (f64::INFINITY, 0.0f64);
        for v in values.into_iter().filter(|v| v.is_finite() && *v > 0.0) {
            (min, max) = (min.min(v), max.max(v));
        }
        if max == 0.0 {
            return None;
        }
        // The slack keeps an exact power of ten, whose log10 may land a hair off, on its decade.
        let lo = (min.log10() + 1e-9).floor() as i32;
        let hi = ((max.log10() - 1e-9).ceil() as i32).max(lo + 1);
        Some(LogAxis { lo, hi })
    }

    /// Where `v` lies along the axis: 0 at 10^lo, 1 at 10^hi.
    pub fn fraction(self, v: f64) -> f64 {
        (v.log10() - f64::from(self.lo)) / f64::from(self.hi - self.lo)
    }

    /// Every decade from 10^lo to 10^hi, with 2 and 5 between them on a short axis.
    pub fn ticks(self) -> Vec<Tick> {
        let mantissas: &[u8] = if self.hi - self.lo <= SHORT_DECADES { &[1, 2, 5] } else { &[1] };
        let mut ticks: Vec<Tick> =
            (self.lo..self.hi).flat_map(|exponent| mantissas.iter().map(move |&mantissa| Tick { mantissa, exponent })).collect();
        ticks.push(Tick { mantissa: 1, exponent: self.hi });
        ticks
    }
}

#[cfg(test)]
mod tests {
    use super::{LogAxis, Tick};

    fn labels(axis: LogAxis) -> Vec<String> {
        axis.ticks().into_iter().map(Tick::label).collect()
    }

    #[test]
    fn the_axis_covers_its_values_in_whole_decades() {
        assert_eq!(LogAxis::covering([0.003, 0.04, 0.2]), Some(LogAxis { lo: -3, hi: 0 }));
        // Exact powers of ten stay on their decade; one value still spans a decade.
        assert_eq!(LogAxis::covering([1.0, 1000.0]), Some(LogAxis { lo: 0, hi: 3 }));
        assert_eq!(LogAxis::covering([0.001]), Some(LogAxis { lo: -3, hi: -2 }));
        assert_eq!(LogAxis::covering([7.0]), Some(LogAxis { lo: 0, hi: 1 }));
        // Zero, negative and non-finite values are not placed; with none left there is no axis.
        assert_eq!(LogAxis::covering([0.0, -1.0, f64::NAN, 30.0]), Some(LogAxis { lo: 1, hi: 2 }));
        assert_eq!(LogAxis::covering([0.0]), None);
    }

    #[test]
    fn long_axes_tick_decades_and_short_ones_two_and_five_too() {
        assert_eq!(labels(LogAxis { lo: -4, hi: 0 }), ["0.0001", "0.001", "0.01", "0.1", "1"]);
        assert_eq!(labels(LogAxis { lo: 0, hi: 2 }), ["1", "2", "5", "10", "20", "50", "100"]);
        assert_eq!(labels(LogAxis { lo: -1, hi: 0 }), ["0.1", "0.2", "0.5", "1"]);
        let decades: Vec<bool> = LogAxis { lo: 0, hi: 1 }.ticks().into_iter().map(Tick::is_decade).collect();
        assert_eq!(decades, [true, false, false, true]);
    }

    #[test]
    fn tick_labels_are_written_from_their_digits() {
        let label = |mantissa, exponent| Tick { mantissa, exponent }.label();
        assert_eq!([label(1, -3), label(5, -2), label(2, 0), label(1, 5)], ["0.001", "0.05", "2", "100000"]);
        assert_eq!([label(1, -6), label(2, 6)], ["1e-6", "2e6"]);
    }

    #[test]
    fn fractions_run_from_the_low_decade_to_the_high_one() {
        let axis = LogAxis { lo: -2, hi: 1 };
        for (v, f) in [(0.01, 0.0), (0.1, 1.0 / 3.0), (10.0, 1.0)] {
            assert!((axis.fraction(v) - f).abs() < 1e-12, "{v}: {}", axis.fraction(v));
        }
    }
}
