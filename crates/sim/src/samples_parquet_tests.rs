//! The Parquet file read back (the `parquet` crate's record reader) against the columns and the
//! CSV of the same run; its bytes at 1 and 3 threads; row groups at fixed row boundaries.

use super::*;
use crate::dataset::{SamplesFormat, csv_string, write_dataset_as};
use crate::scenario::prepare;
use crate::simulate::SimInput;
use parquet::file::reader::{FileReader, SerializedFileReader};
use parquet::record::Field;

fn prepared(duration_s: f64) -> crate::scenario::Prepared {
    let mut scenario = crate::Scenario::default_scenario();
    scenario.sampling.duration_s = duration_s;
    prepare(&scenario, "default", None).unwrap()
}

/// A reader of `bytes` (through a temporary file: the reader wants a `ChunkReader`).
fn reader_of(bytes: &[u8]) -> SerializedFileReader<std::fs::File> {
    let mut f = tempfile::tempfile().unwrap();
    std::io::Write::write_all(&mut f, bytes).unwrap();
    SerializedFileReader::new(f).unwrap()
}

fn parquet_bytes(input: &SimInput<'_>, t0: DateTime<Utc>, group_rows: usize) -> Vec<u8> {
    let n_units = input.sensor.n_units();
    let mut w = ParquetSamplesWriter::with_group_rows(Vec::new(), n_units, t0, group_rows).unwrap();
    for r in crate::simulate::simulate(input) {
        w.push(&r).unwrap();
    }
    w.finish().unwrap()
}

/// Every cell read back equals the CSV's text parsed (floats bit for bit, the sun null where the
/// CSV is empty, codes and flags as unsigned integers, utc as the same text), in schema order;
/// 95 rows in groups of 40 give 3 row groups of 40, 40, 15.
#[test]
fn read_back_equals_the_csv() {
    let prep = prepared(9.5);
    for sun in [true, false] {
        let input = SimInput { sun: if sun { Some(&prep.sun) } else { None }, ..SimInput::of(&prep) };
        let bytes = parquet_bytes(&input, prep.t0_utc, 40);
        assert_eq!(&bytes[..4], b"PAR1");
        let reader = reader_of(&bytes);
        let meta = reader.metadata();
        let groups: Vec<i64> = meta.row_groups().iter().map(|g| g.num_rows()).collect();
        assert_eq!(groups, [40, 40, 15]);
        let csv = csv_string(&input, prep.t0_utc);
        let mut lines = csv.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        let mut n = 0;
        for (row, line) in reader.get_row_iter(None).unwrap().zip(lines) {
            let row = row.unwrap();
            let cells: Vec<&str> = line.split(',').collect();
            let fields: Vec<(&String, &Field)> = row.get_column_iter().collect();
            assert_eq!(fields.len(), header.len());
            for (((name, field), want_name), text) in fields.iter().zip(&header).zip(&cells) {
                assert_eq!(name.as_str(), *want_name);
                match field {
                    Field::Double(x) => {
                        assert_eq!(x.to_bits(), text.parse::<f64>().unwrap().to_bits(), "{name}")
                    }
                    Field::Null => assert_eq!(*text, "", "{name}"),
                    Field::UInt(x) => assert_eq!(*x, text.parse::<u32>().unwrap(), "{name}"),
                    Field::Str(s) => assert_eq!(s, text, "{name}"),
                    other => panic!("{name}: unexpected {other:?}"),
                }
            }
            n += 1;
        }
        assert_eq!(n, 95);
        let kv = meta.file_metadata().key_value_metadata().unwrap();
        assert!(
            kv.iter().any(|k| k.key == "skypol.format" && k.value.as_deref() == Some(crate::dataset::FORMAT))
        );
    }
}

/// Same seed, same bytes at 1 and 3 threads, over more than one simulation block, through
/// the dataset writer `skypol simulate` uses; the manifest names the file and the format.
#[test]
fn bytes_do_not_depend_on_the_thread_count() {
    let prep = prepared(230.0);
    let input = SimInput::of(&prep);
    assert!(prep.sampling.n_samples > crate::simulate::BLOCK_SAMPLES);
    let write = |threads: usize| {
        let dir = tempfile::tempdir().unwrap();
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        let s = pool
            .install(|| {
                write_dataset_as(
                    dir.path(),
                    &input,
                    prep.t0_utc,
                    SamplesFormat::Parquet,
                    serde_json::json!({}),
                    &|_| {},
                )
            })
            .unwrap();
        assert_eq!(s.samples_path, dir.path().join("samples.parquet"));
        assert_eq!(s.n_samples, prep.sampling.n_samples);
        let m: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&s.manifest_json).unwrap()).unwrap();
        assert_eq!(
            (m["samples_format"].as_str(), m["samples_file"].as_str()),
            (Some("parquet"), Some("samples.parquet"))
        );
        // No temporary file left, no CSV written.
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
        std::fs::read(&s.samples_path).unwrap()
    };
    let one = write(1);
    assert!(one == write(3), "1 and 3 threads differ");
    let reader = reader_of(&one);
    assert_eq!(reader.metadata().file_metadata().num_rows() as u64, prep.sampling.n_samples);
}
