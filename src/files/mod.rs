//! Files on the floor: whole-or-nothing writes ([`atomic`]: temporary name, then rename) and
//! bounded reads ([`bounded`]: no input is read past a stated size), for every layer above.

pub mod atomic;
pub mod bounded;

pub use atomic::{check_outputs, landing_path, remove_leftover_temporaries, write_atomically, write_atomically_with};
pub use bounded::{
    BoundedReader, MAX_PARTICLE_FILE_BYTES, MAX_TABLE_BYTES, MAX_TEXT_INPUT_BYTES, open_bounded, read_bounded, read_bounded_binary,
    read_bounded_text,
};
