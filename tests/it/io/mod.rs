//! Point-cloud readers and writers, one module per format.

mod ascii;
mod e57;
mod final_line;
mod las;
mod ply;
mod pts;
