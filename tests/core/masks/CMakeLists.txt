hair4d_add_test(NAME masks_plate_mask_test SRCS plate_mask_test.cc DEPS hair4d_masks)
hair4d_add_test(NAME masks_mask_eval_test SRCS mask_eval_test.cc DEPS hair4d_masks)
