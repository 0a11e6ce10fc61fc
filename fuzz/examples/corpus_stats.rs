//! Counts how the inputs of a corpus directory fare, to show that a fuzz run reached the
//! round-trip oracles and not only the early rejections: for every file, the outcome of the
//! loader (`Ok`, or the error's variant), with the same checksum and framing fix-ups as the
//! `transitions_from_bytes` target.
//!
//! `cargo run --manifest-path fuzz/Cargo.toml --example corpus_stats -- fqt fuzz/corpus/transitions_from_bytes`
//! `cargo run --manifest-path fuzz/Cargo.toml --example corpus_stats -- csv fuzz/corpus/transitions_csv`

use std::collections::BTreeMap;
use std::error::Error;
use std::fs;

use fqi_transitions::TransitionSet;

fn outcome<T>(r: &Result<T, fqi_transitions::Error>) -> String {
    match r {
        Ok(_) => "Ok".to_owned(),
        Err(e) => {
            let debug = format!("{e:?}");
            debug.split([' ', '{', '(']).next().unwrap_or("").to_owned()
        }
    }
}

fn with_checksum(mut bytes: Vec<u8>) -> Vec<u8> {
    let body = bytes.len() - 4;
    let crc = crc32fast::hash(&bytes[..body]);
    bytes[body..].copy_from_slice(&crc.to_le_bytes());
    bytes
}

fn main() -> Result<(), Box<dyn Error>> {
    let args: Vec<String> = std::env::args().collect();
    let [_, kind, dir] = args.as_slice() else {
        return Err("usage: corpus_stats fqt|csv DIR".into());
    };
    let mut counts: BTreeMap<String, usize> = BTreeMap::new();
    let mut files = 0;
    for entry in fs::read_dir(dir)? {
        let data = fs::read(entry?.path())?;
        files += 1;
        if kind == "csv" {
            *counts
                .entry(outcome(&TransitionSet::read_csv(&data[..])))
                .or_default() += 1;
            continue;
        }
        let mut tried = vec![("raw", data.clone())];
        if data.len() >= 32 {
            let fixed = with_checksum(data.clone());
            let header_len = u64::from_le_bytes(data[12..20].try_into()?);
            let room = (data.len() - 32) as u64;
            if header_len <= room {
                let mut framed = data.clone();
                framed[20..28].copy_from_slice(&(room - header_len).to_le_bytes());
                tried.push(("framed+crc", with_checksum(framed)));
            }
            tried.push(("crc", fixed));
        }
        for (how, bytes) in tried {
            let key = format!("{how}: {}", outcome(&TransitionSet::from_bytes(&bytes)));
            *counts.entry(key).or_default() += 1;
        }
    }
    println!("{files} files in {dir}");
    for (k, n) in counts {
        println!("{n:6}  {k}");
    }
    Ok(())
}
