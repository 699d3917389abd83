/* QEMU's mps2-an386 (ARM AN386 FPGA image on an MPS2 board): a Cortex-M4 with FPU. Code runs from
   SSRAM1 at 0x0 (4 MiB), data from SSRAM2/3 at 0x2000_0000; 256 KiB of it is used here. */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 4M
  RAM : ORIGIN = 0x20000000, LENGTH = 256K
}
