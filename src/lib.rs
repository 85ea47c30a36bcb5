//! magpile: a 2-D discrete element engine for piles of magnetized spherical grains
//! (Fazekas, Kertész, Wolf, PRE 71, 061303, 2005), with a C ABI.

pub mod measure;
