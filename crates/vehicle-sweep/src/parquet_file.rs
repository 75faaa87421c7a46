//! The rows as Apache Parquet (the `parquet` feature): the columns of [`row::columns`], typed by
//! their [`Kind`], Snappy-compressed, in row groups of [`ROW_GROUP`] runs.
//!
//! Integers are INT64 with the unsigned 64-bit logical type (`run`, `seed`, `epa_violations`),
//! numbers DOUBLE (the exact `f64` of the CSV's round-trip text), text UTF-8 strings; `seed` and
//! the energy columns are optional (null where the CSV has an empty field). Rows are buffered
//! one row group at a time and written in spec order; [`ParquetRows::finish`] writes the last
//! group and the footer, so a sweep that stops on an error still leaves a readable file with the
//! rows it had.

use std::fs::File;
use std::sync::Arc;

use parquet::basic::{Compression, LogicalType, Repetition, Type as Physical};
use parquet::data_type::{ByteArray, ByteArrayType, DoubleType, Int64Type};
use parquet::errors::ParquetError;
use parquet::file::properties::WriterProperties;
use parquet::file::writer::SerializedFileWriter;
use parquet::schema::types::Type;

use crate::row::{self, Cell, Kind, Row};

/// Runs per row group.
pub const ROW_GROUP: usize = 4096;

/// A Parquet file being written, one row group at a time.
pub struct ParquetRows {
    writer: SerializedFileWriter<File>,
    kinds: Vec<Kind>,
    /// The rows of the group not yet written, as cells.
    group: Vec<Vec<Cell>>,
}

impl ParquetRows {
    /// Creates the file with the schema of a sweep over `parameters`.
    pub fn create(file: File, parameters: &[String]) -> Result<ParquetRows, ParquetError> {
        let columns = row::columns(parameters);
        let fields = columns
            .iter()
            .map(|&(name, kind)| column_type(name, kind).map(Arc::new))
            .collect::<Result<Vec<_>, _>>()?;
        let schema = Type::group_type_builder("sweep")
            .with_fields(fields)
            .build()?;
        let props = WriterProperties::builder()
            .set_compression(Compression::SNAPPY)
            .set_created_by(format!("vehicle-body sweep {}", env!("CARGO_PKG_VERSION")))
            .build();
        Ok(ParquetRows {
            writer: SerializedFileWriter::new(file, Arc::new(schema), Arc::new(props))?,
            kinds: columns.into_iter().map(|(_, k)| k).collect(),
            group: Vec::new(),
        })
    }

    /// Adds a row; writes a row group when [`ROW_GROUP`] rows are waiting.
    pub fn push(&mut self, r: &Row) -> Result<(), ParquetError> {
        let cells = row::cells(r);
        debug_assert_eq!(
            cells.iter().map(Cell::kind).collect::<Vec<_>>(),
            self.kinds,
            "row::cells and row::columns disagree"
        );
        self.group.push(cells);
        if self.group.len() >= ROW_GROUP {
            self.write_group()?;
        }
        Ok(())
    }

    /// Writes the waiting rows and the footer.
    pub fn finish(mut self) -> Result<(), ParquetError> {
        self.write_group()?;
        self.writer.close()?;
        Ok(())
    }

    fn write_group(&mut self) -> Result<(), ParquetError> {
        if self.group.is_empty() {
            return Ok(());
        }
        let rows = std::mem::take(&mut self.group);
        let mut rg = self.writer.next_row_group()?;
        let mut col = 0;
        while let Some(mut w) = rg.next_column()? {
            let cells = rows.iter().map(|r| &r[col]);
            match self.kinds[col] {
                Kind::Int | Kind::MaybeInt => {
                    let (values, defs) = present(cells, |c| match c {
                        Cell::Int(n) | Cell::MaybeInt(Some(n)) => Some(*n as i64),
                        _ => None,
                    });
                    let defs = (self.kinds[col] == Kind::MaybeInt).then_some(&defs[..]);
                    w.typed::<Int64Type>().write_batch(&values, defs, None)?;
                }
                Kind::Real | Kind::MaybeReal => {
                    let (values, defs) = present(cells, |c| match c {
                        Cell::Real(x) | Cell::MaybeReal(Some(x)) => Some(*x),
                        _ => None,
                    });
                    let defs = (self.kinds[col] == Kind::MaybeReal).then_some(&defs[..]);
                    w.typed::<DoubleType>().write_batch(&values, defs, None)?;
                }
                Kind::Text => {
                    let values: Vec<ByteArray> = cells
                        .map(|c| match c {
                            Cell::Text(s) => ByteArray::from(s.as_str()),
                            _ => unreachable!("a text column holds text"),
                        })
                        .collect();
                    w.typed::<ByteArrayType>()
                        .write_batch(&values, None, None)?;
                }
            }
            w.close()?;
            col += 1;
        }
        rg.close()?;
        Ok(())
    }
}

/// The present values of a column and its definition levels (1 present, 0 null).
fn present<'a, T>(
    cells: impl Iterator<Item = &'a Cell>,
    value: impl Fn(&Cell) -> Option<T>,
) -> (Vec<T>, Vec<i16>) {
    let mut values = Vec::new();
    let mut defs = Vec::new();
    for c in cells {
        match value(c) {
            Some(v) => {
                values.push(v);
                defs.push(1);
            }
            None => defs.push(0),
        }
    }
    (values, defs)
}

/// The Parquet type of a column.
fn column_type(name: &str, kind: Kind) -> Result<Type, ParquetError> {
    let (physical, logical, repetition) = match kind {
        Kind::Int => (Physical::INT64, Some(unsigned()), Repetition::REQUIRED),
        Kind::MaybeInt => (Physical::INT64, Some(unsigned()), Repetition::OPTIONAL),
        Kind::Real => (Physical::DOUBLE, None, Repetition::REQUIRED),
        Kind::MaybeReal => (Physical::DOUBLE, None, Repetition::OPTIONAL),
        Kind::Text => (
            Physical::BYTE_ARRAY,
            Some(LogicalType::String),
            Repetition::REQUIRED,
        ),
    };
    Type::primitive_type_builder(name, physical)
        .with_logical_type(logical)
        .with_repetition(repetition)
        .build()
}

fn unsigned() -> LogicalType {
    LogicalType::Integer {
        bit_width: 64,
        is_signed: false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::row::tests::sample;
    use parquet::file::reader::{FileReader, SerializedFileReader};
    use parquet::record::Field;

    /// What the reader gives back for a cell.
    fn field(c: &Cell) -> Field {
        match c {
            Cell::Int(n) | Cell::MaybeInt(Some(n)) => Field::ULong(*n),
            Cell::Real(x) | Cell::MaybeReal(Some(x)) => Field::Double(*x),
            Cell::MaybeInt(None) | Cell::MaybeReal(None) => Field::Null,
            Cell::Text(s) => Field::Str(s.clone()),
        }
    }

    #[test]
    fn rows_read_back_exactly_with_nulls_over_several_row_groups() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("sweep.parquet");
        let params = vec!["m".to_string(), "Cr".to_string()];
        let n = ROW_GROUP + 3;
        let rows: Vec<Row> = (0..n)
            .map(|i| {
                let mut r = sample(i);
                if i % 2 == 1 {
                    r.seed = Some(u64::MAX - i as u64);
                    r.energy_wh_per_km = Some([100.0 + 1.0 / (i as f64 + 3.0), 0.1]);
                }
                r
            })
            .collect();
        let mut w = ParquetRows::create(File::create(&path).unwrap(), &params).unwrap();
        for r in &rows {
            w.push(r).unwrap();
        }
        w.finish().unwrap();

        let reader = SerializedFileReader::new(File::open(&path).unwrap()).unwrap();
        assert_eq!(reader.metadata().num_row_groups(), 2);
        let names: Vec<String> = reader
            .metadata()
            .file_metadata()
            .schema_descr()
            .columns()
            .iter()
            .map(|c| c.name().to_string())
            .collect();
        assert_eq!(names.join(","), row::header(&params));
        let back: Vec<_> = reader.into_iter().map(Result::unwrap).collect();
        assert_eq!(back.len(), n);
        for (r, got) in rows.iter().zip(&back) {
            let want: Vec<Field> = row::cells(r).iter().map(field).collect();
            let got: Vec<Field> = got.get_column_iter().map(|(_, f)| f.clone()).collect();
            assert_eq!(got, want, "run {}", r.run);
        }
    }
}
