//! CSV tables through the `csv` crate (quoting, one header line, RFC 4180), so pandas, Excel and R read them
//! as they are. Every column name carries its unit as a suffix (`travel_m`, `draft_n`, `wear_total_mm`);
//! a name without one is a label, a count or dimensionless (README, "Data files").

/// A table being built: the header, then rows of the same width.
pub struct CsvTable {
    w: csv::Writer<Vec<u8>>,
    width: usize,
}

impl CsvTable {
    /// A table with these column names.
    pub fn new<S: AsRef<str>>(header: &[S]) -> CsvTable {
        let mut w = csv::WriterBuilder::new()
            .terminator(csv::Terminator::Any(b'\n'))
            .from_writer(Vec::new());
        // Writing into memory cannot fail.
        let _ = w.write_record(header.iter().map(|s| s.as_ref()));
        CsvTable {
            w,
            width: header.len(),
        }
    }

    /// Append one row; it must have as many fields as the header (checked in debug builds).
    pub fn row<S: AsRef<str>>(&mut self, fields: &[S]) {
        debug_assert_eq!(fields.len(), self.width, "CSV row width");
        let _ = self.w.write_record(fields.iter().map(|s| s.as_ref()));
    }

    /// The CSV text.
    pub fn finish(self) -> String {
        let bytes = self.w.into_inner().unwrap_or_default();
        String::from_utf8(bytes).unwrap_or_default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quotes_fields_with_commas_and_reads_back() {
        let mut t = CsvTable::new(&["label", "draft_n"]);
        t.row(&["a, b", "1.5"]);
        t.row(&["c", ""]);
        let text = t.finish();
        assert_eq!(text, "label,draft_n\n\"a, b\",1.5\nc,\n");
        let mut r = csv::Reader::from_reader(text.as_bytes());
        let rows: Vec<csv::StringRecord> = r.records().map(|x| x.unwrap()).collect();
        assert_eq!(&rows[0][0], "a, b");
        assert_eq!(r.headers().unwrap().len(), 2);
    }
}
