//! Registration and cleaning, through the library and through `asbuilt register` / `asbuilt clean`.

mod clean;
mod clean_cli;
mod register;
mod register_cli;
