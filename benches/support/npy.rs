//! `.npy` files for handing benchmark data to the Python peers (numpy reads them without parsing).

use std::io::Write;
use std::path::Path;

/// A little-endian `.npy` file of an n × 3 (or n) array.
pub fn write_npy(path: &Path, descr: &str, cols: usize, rows: usize, bytes: &[u8]) {
    let shape = if cols == 1 { format!("({rows},)") } else { format!("({rows}, {cols})") };
    let mut header = format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': {shape}, }}");
    while (10 + header.len() + 1) % 64 != 0 {
        header.push(' ');
    }
    header.push('\n');
    let mut f = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    f.write_all(b"\x93NUMPY\x01\x00").unwrap();
    f.write_all(&(header.len() as u16).to_le_bytes()).unwrap();
    f.write_all(header.as_bytes()).unwrap();
    f.write_all(bytes).unwrap();
}

pub fn f64_bytes(v: impl Iterator<Item = f64>) -> Vec<u8> {
    v.flat_map(|x| x.to_le_bytes()).collect()
}
