#![no_std]
//! wcsph core
