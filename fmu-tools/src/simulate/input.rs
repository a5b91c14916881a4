//! `--input-file`: a CSV in fmpy's input layout (a time column first, then one column per input, named as the
//! model names it), sampled as fmpy's `Input` samples it: Real continuous inputs interpolated linearly, every
//! other input held at its last value; rows with the same time stamp are a step (the value after it is taken
//! from that time on); before the first row and after the last the end values are held.

use std::path::Path;
use std::sync::Arc;

use fmi_host::cosim::TimeFunction;

/// The table of an input file: the time column and one column per named input.
#[derive(Debug, Clone, PartialEq)]
pub struct InputTable {
    /// The names of the columns after the time column, as the header spells them.
    pub names: Vec<String>,
    /// The time of each row \[s\], never decreasing.
    pub time_s: Arc<[f64]>,
    /// The values, column by column (`true`/`false` read as 1 and 0).
    pub columns: Vec<Vec<f64>>,
}

impl InputTable {
    /// Reads an input CSV: a header of names (quoted or not), the first one the time; then rows of numbers (or
    /// `true`/`false`). The time must not decrease.
    pub fn read(path: &Path) -> Result<Self, String> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("input file {}: {e}", path.display()))?;
        Self::parse(&text).map_err(|e| format!("input file {}: {e}", path.display()))
    }

    /// [`Self::read`] from the text.
    pub fn parse(text: &str) -> Result<Self, String> {
        let mut reader = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .from_reader(text.as_bytes());
        let header = reader
            .headers()
            .map_err(|e| format!("cannot read the header: {e}"))?
            .clone();
        if header.len() < 2 {
            return Err("the header needs a time column and at least one input column".into());
        }
        let names: Vec<String> = header.iter().skip(1).map(str::to_string).collect();
        let mut time_s = Vec::new();
        let mut columns = vec![Vec::new(); names.len()];
        for (index, row) in reader.records().enumerate() {
            let line = index + 2;
            let row = row.map_err(|e| format!("line {line}: {e}"))?;
            if row.len() != header.len() {
                return Err(format!(
                    "line {line} has {} fields, the header {}",
                    row.len(),
                    header.len()
                ));
            }
            let number = |field: &str, column: &str| -> Result<f64, String> {
                match field.to_ascii_lowercase().as_str() {
                    "true" => Ok(1.0),
                    "false" => Ok(0.0),
                    _ => field.parse::<f64>().map_err(|_| {
                        format!("line {line}, column {column:?}: {field:?} is not a number")
                    }),
                }
            };
            let time = number(&row[0], &header[0])?;
            if !time.is_finite() {
                return Err(format!("line {line}: the time {time} is not finite"));
            }
            if time_s.last().is_some_and(|&last| time < last) {
                return Err(format!(
                    "line {line}: the time {time} s is before the row above it: times must not decrease"
                ));
            }
            time_s.push(time);
            for (index, (column, field)) in columns.iter_mut().zip(row.iter().skip(1)).enumerate() {
                column.push(number(field, &header[index + 1])?);
            }
        }
        if time_s.is_empty() {
            return Err("no rows after the header".into());
        }
        Ok(Self {
            names,
            time_s: time_s.into(),
            columns,
        })
    }

    /// Column `index` as a function of time: interpolated (`continuous`) or held.
    pub fn signal(&self, index: usize, continuous: bool) -> InputColumn {
        InputColumn {
            time_s: Arc::clone(&self.time_s),
            values: self.columns[index].clone(),
            continuous,
        }
    }
}

/// One column of an input file, sampled as fmpy's `Input.interpolate` samples it after an event.
#[derive(Debug, Clone, PartialEq)]
pub struct InputColumn {
    time_s: Arc<[f64]>,
    values: Vec<f64>,
    continuous: bool,
}

/// `math.isclose` with Python's default relative tolerance, as fmpy compares times.
fn is_close(a: f64, b: f64) -> bool {
    a == b || (a - b).abs() <= 1e-9 * a.abs().max(b.abs())
}

impl TimeFunction for InputColumn {
    fn value_at(&self, time_s: f64) -> f64 {
        let (t, v) = (&self.time_s, &self.values);
        let n = t.len();
        if n < 2 {
            return v[0];
        }
        // The first row at or after `time_s` (numpy's searchsorted, side left).
        let i0 = t.partition_point(|&ti| ti < time_s);
        if i0 == 0 {
            return v[0];
        }
        if i0 == n {
            return v[n - 1];
        }
        if !self.continuous {
            let mut i = i0 - 1;
            while i + 1 < n && (t[i + 1] < time_s || is_close(time_s, t[i + 1])) {
                i += 1;
            }
            return v[i];
        }
        if is_close(time_s, t[i0]) && i0 < n - 1 && is_close(t[i0], t[i0 + 1]) {
            // A step at this time: the value after it.
            let mut i = i0;
            while i < n - 1 && is_close(t[i], t[i + 1]) {
                i += 1;
            }
            return v[i];
        }
        let (t0, t1) = (t[i0 - 1], t[i0]);
        let w0 = (t1 - time_s) / (t1 - t0);
        let w1 = 1.0 - w0;
        w0 * v[i0 - 1] + w1 * v[i0]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TABLE: &str = "\"time\",\"u\",\"k\"\n0,0,1\n1,2,1\n1,5,3\n2,7,true\n";

    #[test]
    fn real_inputs_are_interpolated_and_held_outside() {
        let table = InputTable::parse(TABLE).unwrap();
        let u = table.signal(0, true);
        assert_eq!(u.value_at(-1.0), 0.0);
        assert_eq!(u.value_at(0.5), 1.0);
        assert_eq!(u.value_at(1.5), 6.0);
        assert_eq!(u.value_at(9.0), 7.0);
    }

    #[test]
    fn a_repeated_time_stamp_is_a_step_taken_at_its_time() {
        let table = InputTable::parse(TABLE).unwrap();
        let u = table.signal(0, true);
        assert_eq!(u.value_at(1.0), 5.0);
        assert_eq!(u.value_at(0.999_999), 1.999_998);
        let k = table.signal(1, false);
        assert_eq!(k.value_at(0.999), 1.0);
        assert_eq!(k.value_at(1.0), 3.0);
        assert_eq!(k.value_at(1.5), 3.0);
        assert_eq!(k.value_at(2.0), 1.0);
    }

    #[test]
    fn bad_files_say_where() {
        assert!(InputTable::parse("time,u\n1,0\n0,1\n")
            .unwrap_err()
            .contains("line 3"));
        assert!(InputTable::parse("time,u\n0,x\n")
            .unwrap_err()
            .contains("\"x\" is not a number"));
        assert!(InputTable::parse("time\n0\n").is_err());
        assert!(InputTable::parse("time,u\n").is_err());
    }
}
