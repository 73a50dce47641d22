// Sensor node configuration: everything a build needs to know, in one place. Every value can also
// be set from platformio.ini (build_flags = -DSENSOR_ID=3 ...), which wins over the defaults here.
// firmware/README.md explains the sensor ids (body segments), groups and wiring.
#ifndef BODYPAD_SENSOR_CONFIG_H
#define BODYPAD_SENSOR_CONFIG_H

// ---- Identity -------------------------------------------------------------------------------
// sensor_id 0-254, unique in one user's set (PROTOCOL.md section 4). bodypad's default placement:
// 0 chest, 1 head, 2 left upper arm, 3 right upper arm, 4 left forearm, 5 right forearm,
// 6 left thigh, 7 right thigh, 8 left shin, 9 right shin.
#ifndef SENSOR_ID
#define SENSOR_ID 0
#endif
// One radio channel and one receiver radio per group of at most five sensors (the paper, §III-A:
// one radio for five senders already cut the rate five-fold). Pipe = slot on that radio (0-5).
#ifndef SENSOR_GROUP
#define SENSOR_GROUP (SENSOR_ID / 5)
#endif
#ifndef SENSOR_PIPE
#define SENSOR_PIPE (SENSOR_ID % 5)
#endif
// 32-bit board id for HELLO; 0 = take it from the chip where there is one (ESP32 eFuse MAC),
// else unknown.
#ifndef SENSOR_UID
#define SENSOR_UID 0
#endif

// ---- IMU --------------------------------------------------------------------------------------
#define IMU_PART_MPU6050 1  // BP_IMU_MPU6050
#define IMU_PART_ICM20948 4 // BP_IMU_ICM20948
#ifndef IMU_PART
#define IMU_PART IMU_PART_MPU6050
#endif
#ifndef IMU_I2C_ADDRESS
#define IMU_I2C_ADDRESS 0x68 // AD0 low; 0x69 with AD0 high (the SparkFun ICM-20948 board's default)
#endif
// The driver picks the nearest rate the part has and HELLO announces it. 100 Hz keeps five senders
// on one radio channel inside the budget (firmware/README.md, "Throughput budget"); 200 Hz wants
// at most two senders per receiver radio.
#ifndef IMU_ODR_HZ
#define IMU_ODR_HZ 100
#endif
#ifndef IMU_ACC_RANGE_G
#define IMU_ACC_RANGE_G 16 // 2, 4, 8, 16
#endif
#ifndef IMU_GYR_RANGE_DPS
#define IMU_GYR_RANGE_DPS 2000 // 250, 500, 1000, 2000
#endif
#ifndef I2C_CLOCK_HZ
#define I2C_CLOCK_HZ 400000 // fast mode: a 14-byte burst takes about 0.4 ms
#endif

// ---- Radio (nRF24L01+) -----------------------------------------------------------------------
// Channel per group: 2400 + n MHz. At 2 Mbps a channel needs 2 MHz (nRF24L01+ Product
// Specification v1.0, "non-overlapping channel spacing"); these sit 4 MHz apart at the top of the
// 2.4 GHz ISM band (which ends at 2483.5 MHz), above Wi-Fi channels 1-11. Check your local Wi-Fi.
#ifndef RADIO_GROUP_CHANNELS
#define RADIO_GROUP_CHANNELS {76, 80, 72, 68}
#endif
#ifndef RADIO_PA_LEVEL
#define RADIO_PA_LEVEL RF24_PA_HIGH
#endif
// Auto-retransmit (SETUP_RETR): delay in 250 us steps above 250 us, and count. Senders of one group
// use different delays so two that collided do not collide again on every retry.
#ifndef RADIO_RETRY_DELAY
#define RADIO_RETRY_DELAY (SENSOR_PIPE + 1)
#endif
#ifndef RADIO_RETRY_COUNT
#define RADIO_RETRY_COUNT 2
#endif

// ---- Firmware version (HELLO) ------------------------------------------------------------------
#define FW_MAJOR 1
#define FW_MINOR 0
#define FW_PATCH 0

// ---- Board pins ---------------------------------------------------------------------------------
#if defined(ARDUINO_ARCH_ESP32)
// ESP32 DevKit (esp32dev). I2C on the default pins, the nRF24L01 on VSPI.
#ifndef PIN_IMU_INT
#define PIN_IMU_INT 4     // IMU INT / INT1; -1 to poll the data-ready flag over I2C instead
#endif
#ifndef PIN_RADIO_CE
#define PIN_RADIO_CE 17
#endif
#ifndef PIN_RADIO_CSN
#define PIN_RADIO_CSN 5   // VSPI: SCK 18, MISO 19, MOSI 23
#endif
#ifndef PIN_I2C_SDA
#define PIN_I2C_SDA 21
#endif
#ifndef PIN_I2C_SCL
#define PIN_I2C_SCL 22
#endif
#ifndef PIN_LED
#define PIN_LED 2         // on-board LED
#endif
#ifndef PIN_BATTERY
#define PIN_BATTERY 34    // ADC1 channel 6, input only
#endif
#ifndef BATTERY_R_TOP_OHM
#define BATTERY_R_TOP_OHM 100000UL
#endif
#ifndef BATTERY_R_BOTTOM_OHM
#define BATTERY_R_BOTTOM_OHM 100000UL // 4.2 V -> 2.1 V at the pin, within the 11 dB range
#endif
#else
// Arduino Pro Mini 3.3 V / 8 MHz (ATmega328P).
#ifndef PIN_IMU_INT
#define PIN_IMU_INT 2     // INT0; -1 to poll instead
#endif
#ifndef PIN_RADIO_CE
#define PIN_RADIO_CE 9
#endif
#ifndef PIN_RADIO_CSN
#define PIN_RADIO_CSN 10  // hardware SPI: SCK 13, MISO 12, MOSI 11 (I2C: SDA A4, SCL A5)
#endif
#ifndef PIN_LED
#define PIN_LED 4         // external LED + 330 ohm: the board's LED is on D13 = SCK, used by SPI
#endif
#ifndef PIN_BATTERY
#define PIN_BATTERY A0
#endif
// 1 M / 270 k: 4.2 V -> 0.89 V, under the 1.1 V internal reference; draws 3.3 uA. A 100 nF
// capacitor from A0 to ground feeds the ADC's sample-and-hold (ATmega328P datasheet, "Analog
// Input Circuitry": source impedance 10 kOhm or less).
#ifndef BATTERY_R_TOP_OHM
#define BATTERY_R_TOP_OHM 1000000UL
#endif
#ifndef BATTERY_R_BOTTOM_OHM
#define BATTERY_R_BOTTOM_OHM 270000UL
#endif
#ifndef BATTERY_ADC_VREF_MV
#define BATTERY_ADC_VREF_MV 1100 // internal reference; calibrate per chip (1.0-1.2 V)
#endif
#ifndef BATTERY_ADC_COUNTS
#define BATTERY_ADC_COUNTS 1024
#endif
#endif

#endif
