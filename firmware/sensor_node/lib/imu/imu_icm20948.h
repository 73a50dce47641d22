// TDK InvenSense ICM-20948 (9-axis: accelerometer, gyroscope, AK09916 magnetometer) driver.
// Sources: "ICM-20948 Datasheet", DS-000189 rev 1.3 ("DS": register map tables per user bank,
// register descriptions, and the "Orientation of Axes" figure), and the AKM "AK09916C" datasheet
// ("AK": register map and descriptions).
//
// The AK09916 sits on the ICM-20948's auxiliary I2C bus. The driver puts the ICM-20948 in bypass
// mode (INT_PIN_CFG.BYPASS_EN with USER_CTRL.I2C_MST_EN = 0), so the magnetometer answers at 0x0C
// on the host's bus and is read directly.
#ifndef BODYPAD_IMU_ICM20948_H
#define BODYPAD_IMU_ICM20948_H

#include "imu.h"

namespace icm20948 {
const uint8_t ADDRESS_AD0_LOW = 0x68; // DS, I2C interface: b110100X, X = the AD0 pin
const uint8_t ADDRESS_AD0_HIGH = 0x69;

const uint8_t REG_BANK_SEL = 0x7F; // every bank; USER_BANK in bits 5:4

// User bank 0
const uint8_t WHO_AM_I = 0x00; // reads 0xEA
const uint8_t USER_CTRL = 0x03;
const uint8_t LP_CONFIG = 0x05;
const uint8_t PWR_MGMT_1 = 0x06;
const uint8_t PWR_MGMT_2 = 0x07;
const uint8_t INT_PIN_CFG = 0x0F;
const uint8_t INT_ENABLE_1 = 0x11;   // RAW_DATA_0_RDY_EN = bit 0
const uint8_t INT_STATUS_1 = 0x1A;   // RAW_DATA_0_RDY_INT = bit 0
const uint8_t ACCEL_XOUT_H = 0x2D;   // 0x2D-0x32 accel, 0x33-0x38 gyro, 0x39-0x3A temperature

// User bank 2
const uint8_t GYRO_SMPLRT_DIV = 0x00;    // gyro ODR = 1.1 kHz / (1 + div)
const uint8_t GYRO_CONFIG_1 = 0x01;      // GYRO_DLPFCFG[5:3], GYRO_FS_SEL[2:1], GYRO_FCHOICE[0]
const uint8_t ODR_ALIGN_EN = 0x09;
const uint8_t ACCEL_SMPLRT_DIV_1 = 0x10; // bits 11:8; accel ODR = 1.125 kHz / (1 + div)
const uint8_t ACCEL_SMPLRT_DIV_2 = 0x11; // bits 7:0
const uint8_t ACCEL_CONFIG = 0x14;       // ACCEL_DLPFCFG[5:3], ACCEL_FS_SEL[2:1], ACCEL_FCHOICE[0]

const uint8_t WHO_AM_I_VALUE = 0xEA;
const uint8_t PWR_DEVICE_RESET = 0x80;   // PWR_MGMT_1 bit 7
const uint8_t PWR_CLKSEL_AUTO = 0x01;    // CLKSEL = 1: best available clock, SLEEP = 0
const uint8_t INT_PIN_CFG_VALUE = 0x12;  // INT_ANYRD_2CLEAR (bit 4) | BYPASS_EN (bit 1); INT1 active
                                         // high, push-pull, 50 us pulse
const uint8_t INT_RAW_DATA_0_RDY = 0x01;

// AK09916 (AK register map)
const uint8_t AK_ADDRESS = 0x0C;
const uint8_t AK_WIA2 = 0x01;  // device id, reads 0x09
const uint8_t AK_ST1 = 0x10;   // DRDY = bit 0, DOR = bit 1
const uint8_t AK_HXL = 0x11;   // 0x11-0x16 HXL..HZH little-endian, 0x17 reserved (TMPS), 0x18 ST2
const uint8_t AK_CNTL2 = 0x31; // MODE[4:0]
const uint8_t AK_CNTL3 = 0x32; // SRST = bit 0
const uint8_t AK_WIA2_VALUE = 0x09;
const uint8_t AK_ST1_DRDY = 0x01;
const uint8_t AK_ST2_HOFL = 0x08; // magnetic sensor overflow
const uint8_t AK_MODE_CONT_100HZ = 0x08; // continuous measurement mode 4
// 0.15 uT per LSB, +-32752 LSB = +-4912 uT (AK, "Measurement range" / "Sensitivity").
const uint16_t AK_NT_PER_LSB = 150;
const uint16_t MAG_RANGE_UT = 4912;
} // namespace icm20948

class Icm20948 : public ImuDriver {
public:
    Icm20948(I2cBus &bus, uint8_t address) : bus_(bus), address_(address) {}

    bool begin(const ImuConfig &config) override;
    bool dataReady() override;
    bool read(ImuSample &out) override;

    uint8_t model() const override { return 4; } // BP_IMU_ICM20948
    bool hasMag() const override { return true; }
    uint16_t magRangeUt() const override { return icm20948::MAG_RANGE_UT; }

    // Register values begin() chose (exposed for the host tests).
    uint8_t gyroDiv() const { return gyro_div_; }
    uint16_t accelDiv() const { return accel_div_; }
    uint8_t gyroConfig1() const { return gyro_config_1_; }
    uint8_t accelConfig() const { return accel_config_; }
    bool magPresent() const { return mag_ok_; }

    // AK09916 axes to ICM-20948 accelerometer/gyroscope axes, with the rescale from 0.15 uT/LSB
    // onto the announced +-4912 uT full scale (PROTOCOL.md sections 4 and 6). Public for the tests.
    static void magToImuAxes(const int16_t raw[3], int16_t out[3]);

private:
    bool bank(uint8_t n);
    bool write(uint8_t reg, uint8_t value) { return bus_.writeRegister(address_, reg, value); }
    bool readMag(int16_t out[3]);

    I2cBus &bus_;
    uint8_t address_;
    uint8_t bank_ = 0xFF; // unknown until first selected
    uint8_t gyro_div_ = 0;
    uint16_t accel_div_ = 0;
    uint8_t gyro_config_1_ = 0;
    uint8_t accel_config_ = 0;
    bool mag_ok_ = false;
    int16_t last_mag_[3] = {0, 0, 0};
};

#endif
