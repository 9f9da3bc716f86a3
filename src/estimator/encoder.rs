//! The encoder Ψ: a ResNet-18 trunk per camera over the four frames stacked as 12 channels, then a
//! 2×2 stride-2 convolution 512→512 with BatchNorm; the four cameras' maps flattened and concatenated
//! (front, back, right, left) into one feature vector (32,768 values at 288×288).
//!
//! Parameter names follow torchvision's `resnet18` (`conv1`, `bn1`, `layer1.0.conv1`, …), with the
//! trunk under `trunk.` and the reduction under `reduce.` / `reduce_bn.`, so that a PyTorch
//! `state_dict` of the same architecture imports with one key remapping (`downsample.0` →
//! `downsample.conv`, `downsample.1` → `downsample.bn`).

use burn::nn::conv::{Conv2d, Conv2dConfig};
use burn::nn::pool::{MaxPool2d, MaxPool2dConfig};
use burn::nn::{BatchNorm, BatchNormConfig, PaddingConfig2d, Relu};
use burn::prelude::*;

use crate::trial::layout::{paper_camera, PAPER_CAMERAS, PAPER_FRAME_OFFSETS};

/// Cameras per instance: the paper's instance layout's ([`PAPER_CAMERAS`]), which the encoder's
/// weights are shaped for.
pub const CAMERA_COUNT: usize = PAPER_CAMERAS.len();
/// Frames per instance: the paper's layout's ([`PAPER_FRAME_OFFSETS`]).
pub const FRAME_COUNT: usize = PAPER_FRAME_OFFSETS.len();
/// Input channels per camera: the frames × RGB.
pub const INPUT_CHANNELS: usize = FRAME_COUNT * 3;
/// Channels of the trunk's last stage and of the reduction.
pub const TRUNK_CHANNELS: usize = 512;
/// Order of the cameras in the feature vector, as indices into the dataset's camera axis: front,
/// back, right, left (the authors' order).
pub const FEATURE_CAMERA_ORDER: [usize; CAMERA_COUNT] = [
    paper_camera("front"),
    paper_camera("back"),
    paper_camera("right"),
    paper_camera("left"),
];

/// Side (px) of the trunk's output map for an input of `image_size` px: five halvings, each
/// `⌈x/2⌉` as the strided 3×3/7×7 convolutions and the padded max-pool compute it.
pub fn trunk_map_size(image_size: usize) -> usize {
    let mut s = image_size;
    for _ in 0..5 {
        s = s.div_ceil(2);
    }
    s
}

/// The smallest image side (px) the encoder takes: five halvings must leave a trunk map of at least
/// 2 × 2 for the 2 × 2 reduction (at 32 px they leave 1 × 1).
pub const MIN_IMAGE_SIZE: usize = 33;

/// Images too small for the encoder.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("{image_size} px images are too small for the encoder: it needs at least {MIN_IMAGE_SIZE} px (its trunk halves an image five times and the reduction needs a 2×2 map); collect at 64 px or more")]
pub struct ImageTooSmall {
    /// The image side (px) refused.
    pub image_size: usize,
}

/// Refuses an image side the encoder cannot take, before any tensor is made.
pub fn check_image_size(image_size: usize) -> Result<(), ImageTooSmall> {
    if image_size < MIN_IMAGE_SIZE {
        return Err(ImageTooSmall { image_size });
    }
    Ok(())
}

/// Side (px) of the reduced map per camera: the 2×2 stride-2 convolution without padding.
pub fn reduced_map_size(image_size: usize) -> usize {
    trunk_map_size(image_size) / 2
}

/// Length of the feature vector for images of `image_size` px: 4 cameras × 512 × s × s
/// (32,768 at 288 px, 2,048 at 96 px).
pub fn feature_len(image_size: usize) -> usize {
    let s = reduced_map_size(image_size);
    CAMERA_COUNT * TRUNK_CHANNELS * s * s
}

/// The 1×1 stride-2 projection of a residual block that changes width or resolution.
#[derive(Module, Debug)]
pub struct Downsample {
    /// 1×1 convolution, stride 2, no bias.
    pub conv: Conv2d,
    /// Its BatchNorm.
    pub bn: BatchNorm,
}

/// ResNet's basic residual block: two 3×3 convolutions with BatchNorm and a shortcut.
#[derive(Module, Debug)]
pub struct BasicBlock {
    /// First 3×3 convolution (stride 1 or 2).
    pub conv1: Conv2d,
    /// BatchNorm after `conv1`.
    pub bn1: BatchNorm,
    /// Second 3×3 convolution.
    pub conv2: Conv2d,
    /// BatchNorm after `conv2`.
    pub bn2: BatchNorm,
    /// The shortcut's projection where the shape changes.
    pub downsample: Option<Downsample>,
    relu: Relu,
}

impl BasicBlock {
    fn new(in_ch: usize, out_ch: usize, stride: usize, device: &Device) -> Self {
        let conv3 = |i, o, s| {
            Conv2dConfig::new([i, o], [3, 3])
                .with_stride([s, s])
                .with_padding(PaddingConfig2d::Explicit(1, 1, 1, 1))
                .with_bias(false)
                .init(device)
        };
        let downsample = (stride != 1 || in_ch != out_ch).then(|| Downsample {
            conv: Conv2dConfig::new([in_ch, out_ch], [1, 1])
                .with_stride([stride, stride])
                .with_bias(false)
                .init(device),
            bn: BatchNormConfig::new(out_ch).init(device),
        });
        Self {
            conv1: conv3(in_ch, out_ch, stride),
            bn1: BatchNormConfig::new(out_ch).init(device),
            conv2: conv3(out_ch, out_ch, 1),
            bn2: BatchNormConfig::new(out_ch).init(device),
            downsample,
            relu: Relu::new(),
        }
    }

    /// # Shapes
    /// `[B, C_in, H, W]` → `[B, C_out, H/stride, W/stride]`
    pub fn forward(&self, x: Tensor<4>) -> Tensor<4> {
        let shortcut = match &self.downsample {
            Some(d) => d.bn.forward(d.conv.forward(x.clone())),
            None => x.clone(),
        };
        let y = self.relu.forward(self.bn1.forward(self.conv1.forward(x)));
        let y = self.bn2.forward(self.conv2.forward(y));
        self.relu.forward(y + shortcut)
    }
}

/// ResNet-18 without its average pool and classifier, on 12 input channels.
#[derive(Module, Debug)]
pub struct ResNet18Trunk {
    /// 7×7 stride-2 stem convolution, 12 → 64 channels, no bias.
    pub conv1: Conv2d,
    /// The stem's BatchNorm.
    pub bn1: BatchNorm,
    /// Stage 1: two blocks at 64 channels.
    pub layer1: Vec<BasicBlock>,
    /// Stage 2: two blocks at 128 channels, first strided.
    pub layer2: Vec<BasicBlock>,
    /// Stage 3: two blocks at 256 channels, first strided.
    pub layer3: Vec<BasicBlock>,
    /// Stage 4: two blocks at 512 channels, first strided.
    pub layer4: Vec<BasicBlock>,
    relu: Relu,
    maxpool: MaxPool2d,
}

impl ResNet18Trunk {
    /// A randomly initialised trunk (Kaiming-uniform convolutions, unit BatchNorms).
    pub fn new(device: &Device) -> Self {
        let stage = |i, o, s| {
            vec![
                BasicBlock::new(i, o, s, device),
                BasicBlock::new(o, o, 1, device),
            ]
        };
        Self {
            conv1: Conv2dConfig::new([INPUT_CHANNELS, 64], [7, 7])
                .with_stride([2, 2])
                .with_padding(PaddingConfig2d::Explicit(3, 3, 3, 3))
                .with_bias(false)
                .init(device),
            bn1: BatchNormConfig::new(64).init(device),
            layer1: stage(64, 64, 1),
            layer2: stage(64, 128, 2),
            layer3: stage(128, 256, 2),
            layer4: stage(256, 512, 2),
            relu: Relu::new(),
            maxpool: MaxPool2dConfig::new([3, 3])
                .with_strides([2, 2])
                .with_padding(PaddingConfig2d::Explicit(1, 1, 1, 1))
                .init(),
        }
    }

    /// # Shapes
    /// `[B, 12, H, W]` → `[B, 512, ⌈H/32⌉, ⌈W/32⌉]`
    pub fn forward(&self, x: Tensor<4>) -> Tensor<4> {
        let x = self.relu.forward(self.bn1.forward(self.conv1.forward(x)));
        let mut x = self.maxpool.forward(x);
        for block in self
            .layer1
            .iter()
            .chain(&self.layer2)
            .chain(&self.layer3)
            .chain(&self.layer4)
        {
            x = block.forward(x);
        }
        x
    }
}

/// The encoder Ψ: trunk + reduction, shared by the four cameras.
#[derive(Module, Debug)]
pub struct Encoder {
    /// The ResNet-18 trunk.
    pub trunk: ResNet18Trunk,
    /// 2×2 stride-2 convolution 512 → 512 (with bias).
    pub reduce: Conv2d,
    /// BatchNorm after the reduction.
    pub reduce_bn: BatchNorm,
}

impl Encoder {
    /// A randomly initialised encoder on `device`.
    pub fn new(device: &Device) -> Self {
        Self {
            trunk: ResNet18Trunk::new(device),
            reduce: Conv2dConfig::new([TRUNK_CHANNELS, TRUNK_CHANNELS], [2, 2])
                .with_stride([2, 2])
                .init(device),
            reduce_bn: BatchNormConfig::new(TRUNK_CHANNELS).init(device),
        }
    }

    /// Trunk and reduction maps of camera images.
    ///
    /// # Shapes
    /// `[B, 12, H, W]` → (`[B, 512, H/32, W/32]`, `[B, 512, H/64, W/64]`)
    pub fn maps(&self, x: Tensor<4>) -> (Tensor<4>, Tensor<4>) {
        let trunk = self.trunk.forward(x);
        let reduced = self.reduce_bn.forward(self.reduce.forward(trunk.clone()));
        (trunk, reduced)
    }

    /// Features of whole instances.
    ///
    /// # Shapes
    /// `[B, 4 cameras (feature order), 12, H, W]` → `[B, 4 × 512 × s × s]`, camera-major, each
    /// camera's map flattened channel-major as PyTorch's `flatten` does.
    pub fn features(&self, x: Tensor<5>) -> Tensor<2> {
        let [b, c, ch, h, w] = x.dims();
        let (_, reduced) = self.maps(x.reshape([b * c, ch, h, w]));
        let [_, rc, rh, rw] = reduced.dims();
        reduced.reshape([b, c * rc * rh * rw])
    }
}

/// Packs IMs into the encoder's input: `[N][4 frames][4 cameras][S][S][3]` bytes →
/// `[N, 4 cameras (feature order), 12, S, S]` floats in [0, 1], channel `3·frame + rgb`.
pub fn im_batch(ims: &[&[u8]], image_size: usize, device: &Device) -> Tensor<5> {
    let s = image_size;
    let plane = s * s;
    let mut out = vec![0.0f32; ims.len() * CAMERA_COUNT * INPUT_CHANNELS * plane];
    for (n, im) in ims.iter().enumerate() {
        assert_eq!(
            im.len(),
            FRAME_COUNT * CAMERA_COUNT * plane * 3,
            "IM of the wrong size"
        );
        for (slot, &cam) in FEATURE_CAMERA_ORDER.iter().enumerate() {
            for frame in 0..FRAME_COUNT {
                let src = &im[(frame * CAMERA_COUNT + cam) * plane * 3..][..plane * 3];
                let base = ((n * CAMERA_COUNT + slot) * INPUT_CHANNELS + frame * 3) * plane;
                for (p, px) in src.chunks_exact(3).enumerate() {
                    for (k, &v) in px.iter().enumerate() {
                        out[base + k * plane + p] = v as f32 / 255.0;
                    }
                }
            }
        }
    }
    Tensor::from_data(
        TensorData::new(out, [ims.len(), CAMERA_COUNT, INPUT_CHANNELS, s, s]),
        device,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_smallest_image_leaves_a_reducible_map() {
        assert_eq!(reduced_map_size(MIN_IMAGE_SIZE), 1);
        assert_eq!(reduced_map_size(MIN_IMAGE_SIZE - 1), 0);
        assert!(check_image_size(MIN_IMAGE_SIZE).is_ok());
        assert_eq!(check_image_size(32), Err(ImageTooSmall { image_size: 32 }));
    }

    #[test]
    fn sizes_match_the_design() {
        assert_eq!(trunk_map_size(288), 9);
        assert_eq!(reduced_map_size(288), 4);
        assert_eq!(feature_len(288), 32_768);
        assert_eq!(feature_len(96), 2_048);
    }
}
