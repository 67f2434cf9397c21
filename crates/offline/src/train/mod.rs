//! Training: dataset assembly from voyages, the trainable network of either architecture and
//! the training loop (Adam, MSE, batches, a learning-rate schedule, a held-out split with early
//! stopping, checkpoints and resume), and the onboard fine-tuning of a model on the ship's own
//! recordings.

pub mod checkpoint;
pub mod dataset;
pub mod finetune;
pub mod fit;
pub mod heap;
pub mod hybrid;
pub mod run;
