//! What the master records: a time column and one column per recorded variable, every value as `f64`
//! (Integer and Boolean values are exact in an `f64`; the kind says how to print them), String values as text
//! beside a NaN; and [`ShortestReal`], the way to print a recorded Real.

use std::fmt;

/// How a recorded column is printed and what it came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ColumnKind {
    /// An fmi2Real variable or a source signal.
    Real,
    /// An fmi2Integer or Enumeration variable (whole numbers).
    Integer,
    /// An fmi2Boolean variable (0 or 1).
    Boolean,
    /// An fmi2String variable: its values are in [`Recording::text_column`]; the number column holds NaN.
    String,
}

/// Recorded values, column by column, one row per record tick plus the last row at the stop time.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Recording {
    names: Vec<String>,
    kinds: Vec<ColumnKind>,
    time_s: Vec<f64>,
    columns: Vec<Vec<f64>>,
    /// The values of String columns, row by row; empty for the other columns.
    texts: Vec<Vec<String>>,
}

impl Recording {
    /// An empty recording of the named columns with room for `rows` rows, so recording allocates nothing
    /// until that many rows are reached.
    pub fn with_capacity(columns: Vec<(String, ColumnKind)>, rows: usize) -> Self {
        let (names, kinds): (Vec<_>, Vec<_>) = columns.into_iter().unzip();
        Self {
            columns: names.iter().map(|_| Vec::with_capacity(rows)).collect(),
            texts: kinds
                .iter()
                .map(|kind| match kind {
                    ColumnKind::String => Vec::with_capacity(rows),
                    _ => Vec::new(),
                })
                .collect(),
            names,
            kinds,
            time_s: Vec::with_capacity(rows),
        }
    }

    /// Starts a row at `time_s`; the caller then [`Self::push`]es one value per column, in column order.
    pub fn push_time(&mut self, time_s: f64) {
        self.time_s.push(time_s);
    }

    /// Appends a value to column `column` of the current row.
    pub fn push(&mut self, column: usize, value: f64) {
        self.columns[column].push(value);
    }

    /// Appends a String value to column `column` (of kind [`ColumnKind::String`]) of the current row; its
    /// number column gets NaN.
    pub fn push_text(&mut self, column: usize, value: &str) {
        self.columns[column].push(f64::NAN);
        self.texts[column].push(value.to_string());
    }

    /// The column names, e.g. `vehicle.speed`, `desired_speed`.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// The kind of each column.
    pub fn kinds(&self) -> &[ColumnKind] {
        &self.kinds
    }

    /// The time of each row \[s\].
    pub fn time_s(&self) -> &[f64] {
        &self.time_s
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.time_s.len()
    }

    /// Whether no row was recorded.
    pub fn is_empty(&self) -> bool {
        self.time_s.is_empty()
    }

    /// The values of the column `name`.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|i| self.columns[i].as_slice())
    }

    /// The values of column `index`.
    pub fn column_at(&self, index: usize) -> &[f64] {
        &self.columns[index]
    }

    /// The String values of the column `name` (`None` for a column that is not of kind String).
    pub fn text_column(&self, name: &str) -> Option<&[String]> {
        self.names
            .iter()
            .position(|n| n == name)
            .filter(|&i| self.kinds[i] == ColumnKind::String)
            .map(|i| self.texts[i].as_slice())
    }

    /// The String values of column `index` (empty for a column that is not of kind String).
    pub fn text_column_at(&self, index: usize) -> &[String] {
        &self.texts[index]
    }

    /// The value of `name` at the last row, if recorded.
    pub fn last(&self, name: &str) -> Option<f64> {
        self.column(name).and_then(|c| c.last().copied())
    }
}

/// Prints an `f64` as Python's `repr` (and so fmpy's result files) does: the shortest decimal that reads back to
/// the same number, in positional form from 1e-4 up to 1e16 and in scientific form outside
/// (`2.2250738585072014e-308`, not the 310 characters of Rust's `{}`), `nan`, `inf` and `-inf`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShortestReal(pub f64);

impl fmt::Display for ShortestReal {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let value = self.0;
        if value.is_nan() {
            return f.write_str("nan");
        }
        if value.is_infinite() {
            return f.write_str(if value > 0.0 { "inf" } else { "-inf" });
        }
        let magnitude = value.abs();
        if magnitude == 0.0 || (1e-4..1e16).contains(&magnitude) {
            // Rust's `{}` is the shortest round-trip form, but prints whole numbers without a fraction.
            return if value.fract() == 0.0 {
                write!(f, "{value:.1}")
            } else {
                write!(f, "{value}")
            };
        }
        // `{:e}` gives the shortest round-trip digits; Python writes the exponent with a sign and two digits.
        let text = format!("{value:e}");
        let (mantissa, exponent) = text.split_once('e').unwrap_or((&text, "0"));
        let (sign, digits) = match exponent.strip_prefix('-') {
            Some(digits) => ('-', digits),
            None => ('+', exponent),
        };
        write!(f, "{mantissa}e{sign}{digits:0>2}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reals_print_as_python_repr() {
        for (value, text) in [
            (2.2250738585072014e-308, "2.2250738585072014e-308"),
            (5e-324, "5e-324"),
            (1e-5, "1e-05"),
            (0.0001, "0.0001"),
            (0.1, "0.1"),
            (1.0, "1.0"),
            (-3.0, "-3.0"),
            (0.0, "0.0"),
            (123456.789, "123456.789"),
            (1e16, "1e+16"),
            (1.5e300, "1.5e+300"),
            (f64::NAN, "nan"),
            (f64::NEG_INFINITY, "-inf"),
        ] {
            assert_eq!(ShortestReal(value).to_string(), text);
        }
    }

    #[test]
    fn printed_reals_read_back_to_the_same_number() {
        for value in [
            2.2250738585072014e-308,
            0.1 + 0.2,
            1.0 / 3.0,
            9007199254740993.0,
            4.9e-324,
        ] {
            let text = ShortestReal(value).to_string();
            assert!(text.len() <= 24, "{text}");
            assert_eq!(text.parse::<f64>().unwrap().to_bits(), value.to_bits());
        }
    }

    #[test]
    fn string_columns_keep_their_text() {
        let mut recording = Recording::with_capacity(
            vec![
                ("a".into(), ColumnKind::Real),
                ("s".into(), ColumnKind::String),
            ],
            2,
        );
        recording.push_time(0.0);
        recording.push(0, 1.0);
        recording.push_text(1, "Set me!");
        assert_eq!(
            recording.text_column("s"),
            Some(&["Set me!".to_string()][..])
        );
        assert_eq!(recording.text_column("a"), None);
        assert!(recording.column("s").unwrap()[0].is_nan());
    }
}
