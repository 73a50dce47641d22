// InvenSense MPU-6050 (6-axis) driver.
// Sources: "MPU-6000 and MPU-6050 Register Map and Descriptions", RM-MPU-6000A-00 rev 4.2 (cited as
// "RM Register N", N decimal as in that document), and "MPU-6000 and MPU-6050 Product
// Specification", PS-MPU-6000A-00 rev 3.4 ("PS").
#ifndef BODYPAD_IMU_MPU6050_H
#define BODYPAD_IMU_MPU6050_H

#include "imu.h"

namespace mpu6050 {
const uint8_t ADDRESS_AD0_LOW = 0x68;  // PS, I2C interface: b110100X, X = the AD0 pin
const uint8_t ADDRESS_AD0_HIGH = 0x69;

const uint8_t SMPLRT_DIV = 0x19;        // RM Register 25: sample rate = gyro output rate / (1 + div)
const uint8_t CONFIG = 0x1A;            // RM Register 26: DLPF_CFG[2:0]
const uint8_t GYRO_CONFIG = 0x1B;       // RM Register 27: FS_SEL[4:3]
const uint8_t ACCEL_CONFIG = 0x1C;      // RM Register 28: AFS_SEL[4:3]
const uint8_t INT_PIN_CFG = 0x37;       // RM Register 55
const uint8_t INT_ENABLE = 0x38;        // RM Register 56: DATA_RDY_EN = bit 0
const uint8_t INT_STATUS = 0x3A;        // RM Register 58: DATA_RDY_INT = bit 0
const uint8_t ACCEL_XOUT_H = 0x3B;      // RM Registers 59-64, then TEMP_OUT 65-66, GYRO_OUT 67-72
const uint8_t SIGNAL_PATH_RESET = 0x68; // RM Register 104
const uint8_t USER_CTRL = 0x6A;         // RM Register 106
const uint8_t PWR_MGMT_1 = 0x6B;        // RM Register 107
const uint8_t WHO_AM_I = 0x75;          // RM Register 117: reads 0x68 (AD0 does not change it)

const uint8_t WHO_AM_I_VALUE = 0x68;
const uint8_t PWR_DEVICE_RESET = 0x80;  // RM Register 107 bit 7
const uint8_t PWR_CLKSEL_PLL_XGYRO = 0x01; // RM Register 107 CLKSEL = 1, SLEEP = 0
const uint8_t RESET_GYRO_ACCEL_TEMP = 0x07; // RM Register 104 bits 2:0
// INT_RD_CLEAR (bit 4): any read clears the status; INT active high, push-pull, 50 us pulse.
const uint8_t INT_PIN_CFG_VALUE = 0x10;
const uint8_t INT_DATA_RDY = 0x01;
} // namespace mpu6050

class Mpu6050 : public ImuDriver {
public:
    Mpu6050(I2cBus &bus, uint8_t address) : bus_(bus), address_(address) {}

    bool begin(const ImuConfig &config) override;
    bool dataReady() override;
    bool read(ImuSample &out) override;

    uint8_t model() const override { return 1; } // BP_IMU_MPU6050
    bool hasMag() const override { return false; }
    uint16_t magRangeUt() const override { return 0; }

    // Register values begin() chose (exposed for the host tests).
    uint8_t smplrtDiv() const { return smplrt_div_; }
    uint8_t dlpfCfg() const { return dlpf_cfg_; }

private:
    bool write(uint8_t reg, uint8_t value) { return bus_.writeRegister(address_, reg, value); }

    I2cBus &bus_;
    uint8_t address_;
    uint8_t smplrt_div_ = 0;
    uint8_t dlpf_cfg_ = 0;
};

#endif
