//! The laws: materials and pair constants, the contact, the coating, a sphere on a wall.
pub mod hertz_mindlin;
pub mod lubrication;
pub mod material;
pub mod wall_contact;
